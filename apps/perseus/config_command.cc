// perseus config — the run configuration: every key of `perseus run --config` with its value and
// what it does (the defaults, or a file's settings applied over them), checked as a run would.
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "perseus/pipeline/run_config.h"
#include "perseus/util/file_util.h"
#include "perseus/util/logging.h"

namespace perseus::cli {
namespace {

struct ConfigArgs {
  std::string config;
  std::string out;
};

void Run(const ConfigArgs& a) {
  pipeline::PipelineOptions o;
  if (!a.config.empty()) pipeline::ApplyRunConfig(a.config, &o);  // checks it too
  const std::string text = pipeline::FormatRunConfig(o);
  if (a.out.empty()) {
    std::fputs(text.c_str(), stdout);
    return;
  }
  WriteTextFileAtomically(a.out, text);
  PERSEUS_LOG_INFO("wrote {} ({} keys)", a.out, pipeline::RunConfigKeys().size());
}

}  // namespace

void AddConfigCommand(CLI::App& app) {
  auto a = std::make_shared<ConfigArgs>();
  CLI::App* cmd = app.add_subcommand(
      "config",
      "Print the run configuration: every key of run --config with its value and meaning (the "
      "defaults, or --config FILE applied to them and checked)");
  cmd->add_option("--config", a->config, "A run configuration YAML to apply and check");
  cmd->add_option("-o,--out", a->out, "Write it to this file instead of standard output");
  cmd->callback([a] { Run(*a); });
}

}  // namespace perseus::cli

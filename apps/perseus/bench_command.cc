// perseus demo — render a phantom, run the whole pipeline on it (RGB-D, demo models, simulated
//                robot), evaluate against its CT and print Table 1, with no input from the user.
// perseus bench — the same over the benchmark sequences, in RGB and RGB-D mode.
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <string>

#include "commands.h"
#include "perseus/pipeline/benchmark.h"
#include "perseus/pipeline/report.h"
#include "perseus/pipeline/run_config.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus::cli {
namespace {

std::string DefaultModelsDir() {
  if (const char* env = std::getenv("PERSEUS_MODELS")) return env;
  return PERSEUS_DEFAULT_MODELS_DIR;
}

std::vector<pipeline::SlamMode> ParseModes(const std::string& text) {
  std::vector<pipeline::SlamMode> modes;
  std::stringstream ss(text);
  for (std::string m; std::getline(ss, m, ',');) {
    if (m == "rgb") {
      modes.push_back(pipeline::SlamMode::kRgb);
    } else if (m == "rgbd") {
      modes.push_back(pipeline::SlamMode::kRgbd);
    } else {
      PERSEUS_THROW_INPUT("--modes: expected rgb and/or rgbd, found '{}'", m);
    }
  }
  return modes;
}

struct BenchArgs {
  std::string out = "out/bench";
  std::string data;
  std::string models = DefaultModelsDir();
  std::string sequences;  // comma-separated names; empty = all
  std::string modes = "rgb,rgbd";
  std::string difficulty = "real";
  int frames = 0;
  bool threaded = true;
  bool no_sfm = false;            // skip the SfM (COLMAP) column
  int sfm_every = 0;              // > 0: overrides the bench's SfM frame step
  std::string config;             // run configuration applied to every SLAM run
  std::string depth_under_water;  // depth card of the submerged sequences (empty: the in-air one)
  bool true_depth_prior = false;  // RGB-D with each sequence's rendered true depth
};

void PrintAndWrite(const std::vector<pipeline::BenchRun>& runs, const std::string& out,
                   const std::string& title) {
  const std::string tables = pipeline::FormatBenchTables(runs);
  std::printf("\n%s\n", tables.c_str());
  WriteTextFileAtomically(out + "/table.md", tables);
  WriteTextFileAtomically(out + "/bench.json", pipeline::FormatBenchJson(runs));
  std::printf("tables in %s/table.md, every number in %s/bench.json\n", out.c_str(), out.c_str());
  pipeline::WriteBenchReport(out, runs, title);
  std::printf("pictures with the tables in %s/report.html (and each map in 3D)\n", out.c_str());
}

pipeline::BenchOptions CommonOptions(const BenchArgs& a) {
  pipeline::BenchOptions o;
  o.out_dir = a.out;
  o.data_dir = a.data.empty() ? a.out + "/data" : a.data;
  o.models_dir = a.models;
  o.depth_under_water = a.depth_under_water;
  o.true_depth_prior = a.true_depth_prior;
  o.difficulty = sim::ParseDifficulty(a.difficulty);
  o.frames_override = a.frames;
  o.modes = ParseModes(a.modes);
  if (!a.config.empty()) pipeline::ApplyRunConfig(a.config, &o.pipeline);
  o.pipeline.threaded = a.threaded;
  o.sfm = !a.no_sfm;
  if (a.sfm_every > 0) o.sfm_options.source.every = a.sfm_every;
  return o;
}

void AddDepthUnderWaterOption(CLI::App* cmd, BenchArgs* a) {
  cmd->add_option("--depth-under-water", a->depth_under_water,
                  "Depth model card for the submerged sequences' RGB-D runs, e.g. "
                  "models/perseus_depth_water.yaml (default: the in-air perseus_depth.yaml)")
      ->check(CLI::ExistingFile);
}

}  // namespace

void AddBenchCommand(CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "bench", "Benchmark: simulated phantoms, RGB and RGB-D runs, Table 1 and registration");
  cmd->add_option("--out", a->out, "Output folder (runs, table.md, bench.json)")
      ->capture_default_str();
  cmd->add_option("--data", a->data, "Folder for the rendered sequences (default OUT/data)");
  cmd->add_option("--models", a->models, "Folder of the demo model cards")->capture_default_str();
  cmd->add_option("--sequences", a->sequences,
                  "Comma-separated subset (cao-1,cao-2,cao-3,bph-1,bph-2,bph-sub)");
  cmd->add_option("--modes", a->modes, "rgb, rgbd or both")->capture_default_str();
  cmd->add_option("--difficulty", a->difficulty, "Rendering: easy, real or hard")
      ->capture_default_str();
  cmd->add_option("--frames", a->frames, "Override every sequence's length (quick runs)")
      ->check(GreaterThan(0));
  cmd->add_flag("--no-sfm", a->no_sfm, "Skip the structure-from-motion (COLMAP) column");
  cmd->add_option("--sfm-every", a->sfm_every, "SfM: use every N-th frame (default 5)")
      ->check(GreaterThan(0));
  cmd->add_option("--config", a->config,
                  "Run configuration YAML applied to every SLAM run (as for run --config)");
  AddDepthUnderWaterOption(cmd, a.get());
  cmd->add_flag("--true-depth-prior", a->true_depth_prior,
                "RGB-D runs with each sequence's rendered true depth as a measured prior instead "
                "of the depth model (what SLAM and the map reach when the depth is right)");
  cmd->callback([a] {
    pipeline::BenchOptions o = CommonOptions(*a);
    if (!a->sequences.empty()) {
      std::vector<pipeline::BenchSequence> chosen;
      std::stringstream ss(a->sequences);
      for (std::string name; std::getline(ss, name, ',');) {
        bool found = false;
        for (const auto& s : pipeline::DefaultBenchSequences()) {
          if (s.name == name) {
            chosen.push_back(s);
            found = true;
          }
        }
        PERSEUS_CHECK(found, "--sequences: unknown sequence '{}'", name);
      }
      o.sequences = chosen;
    }
    EnsureWritableDirectory(o.out_dir);
    PrintAndWrite(pipeline::RunBench(o), o.out_dir, "PERSEUS benchmark");
  });
}

void AddDemoCommand(CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  a->out = "out/demo";
  a->modes = "rgbd";
  a->frames = 300;
  a->no_sfm = true;  // the demo shows the pipeline; `perseus bench` has the SfM column
  auto phantom = std::make_shared<std::string>("cao");
  auto submerged = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand(
      "demo", "Render a phantom, run the full pipeline on it, evaluate against its CT");
  cmd->add_option("--phantom", *phantom, "cao or bph")->capture_default_str();
  cmd->add_flag("--submerged", *submerged,
                "The BPH phantom under water, as in a resection, run with its in-water "
                "calibration");
  AddDepthUnderWaterOption(cmd, a.get());
  cmd->add_option("--out", a->out, "Output folder")->capture_default_str();
  cmd->add_option("--models", a->models, "Folder of the demo model cards")->capture_default_str();
  cmd->add_option("--frames", a->frames, "Frames to render (30 fps)")
      ->capture_default_str()
      ->check(GreaterThan(0));
  cmd->add_option("--modes", a->modes, "rgb, rgbd or both")->capture_default_str();
  auto live_view = std::make_shared<int>(-1);
  cmd->add_option("--live-view", *live_view,
                  "Watch the map being built at http://127.0.0.1:PORT/: the video is replayed "
                  "at its own rate (30 fps) with the pipeline's threads, as from a live endoscope")
      ->check(CLI::Range(0, 65535));
  cmd->callback([a, phantom, submerged, live_view] {
    pipeline::BenchOptions o = CommonOptions(*a);
    if (*live_view >= 0) {
      o.pipeline.live_view_port = *live_view;
      o.pipeline.threaded = true;
      o.pipeline.realtime = true;
    }
    const sim::PhantomKind kind = sim::ParsePhantomKind(*phantom);
    PERSEUS_CHECK(!*submerged || kind == sim::PhantomKind::kBph,
                  "demo: --submerged goes with --phantom bph (the demo models know the CAO "
                  "phantom in air only)");
    o.sequences = {{"demo-" + *phantom + (*submerged ? "-sub" : ""), kind,
                    kind == sim::PhantomKind::kCao ? 9101u : 9111u, a->frames, *submerged}};
    o.progress = ProgressOptions{};
    o.pipeline.progress = ProgressOptions{};
    EnsureWritableDirectory(o.out_dir);
    const auto runs = pipeline::RunBench(o);
    for (const auto& r : runs) {
      if (r.ok) std::printf("\n%s", pipeline::FormatRunSummary(r.summary).c_str());
    }
    PrintAndWrite(runs, o.out_dir, "PERSEUS demo");
    for (const auto& r : runs) {
      PERSEUS_CHECK(r.ok, "demo: the {} run failed: {}", r.sequence.name, r.error);
    }
  });
}

}  // namespace perseus::cli

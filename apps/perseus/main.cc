// perseus — the command-line program. Every subcommand is a thin function over the library;
// exceptions become one readable line on stderr and exit code 1, usage errors exit code 2.
#include <malloc.h>

#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "perseus/util/check.h"
#include "perseus/util/logging.h"
#include "perseus/version.h"

int main(int argc, char** argv) {
  // glibc serves allocations above its mmap threshold (128 KiB at start, raised only as such
  // blocks are freed) with fresh zeroed pages from the kernel and returns them on free. The
  // per-frame images, flow fields and grids of the pipeline are 0.1–2 MiB each, so a run spent
  // much of its time in page faults until the threshold had grown: `perseus bench`'s first
  // sequence tracked at 52 ms per frame, the same sequence after another one at 36–41 ms (bph-sub,
  // RGB-D). Keep them in the heap from the start.
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  CLI::App app{
      "PERSEUS: a live, labelled, metric 3D map of the inside of the body from a monocular "
      "endoscope."};
  app.set_version_flag("--version", std::string("perseus ") + PERSEUS_VERSION_STRING);
  bool verbose = false;
  bool quiet = false;
  app.add_flag("-v,--verbose", verbose, "Show debug messages");
  app.add_flag("-q,--quiet", quiet, "Show only warnings and errors");
  app.require_subcommand(1);
  app.fallthrough();

  // One line per subcommand (declared in commands.h).
  perseus::cli::AddCameraCommand(app);
  perseus::cli::AddDemoCommand(app);
  perseus::cli::AddBenchCommand(app);
  perseus::cli::AddRunCommand(app);
  perseus::cli::AddConfigCommand(app);
  perseus::cli::AddViewCommand(app);
  perseus::cli::AddSfmCommand(app);
  perseus::cli::AddHandEyeCommand(app);
  perseus::cli::AddSimulateCommand(app);
  perseus::cli::AddEvalCommand(app);
  perseus::cli::AddInferCommand(app);
  perseus::cli::AddCalibrateCommand(app);
  perseus::cli::AddUndistortCommand(app);

  app.parse_complete_callback([&] {
    perseus::InitLogging(verbose ? perseus::LogLevel::kVerbose
                                 : (quiet ? perseus::LogLevel::kQuiet : perseus::LogLevel::kInfo));
  });

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const perseus::Error& e) {
    std::fprintf(stderr, "perseus: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "perseus: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}

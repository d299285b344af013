// perseus simulate — renders a phantom (CAO airway or BPH prostate) along an exploration
// trajectory and writes a dataset folder with complete ground truth (sim/dataset.h).
#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "perseus/sim/dataset.h"
#include "perseus/util/check.h"

namespace perseus::cli {
namespace {

// Set by Ctrl-C / SIGTERM; the dataset writer stops between frames and cleans up.
std::atomic<bool> g_simulate_cancel{false};
extern "C" void OnSimulateSignal(int) { g_simulate_cancel.store(true); }

}  // namespace

void AddSimulateCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Render a phantom video with depth, labels, poses, CT, robot log, calibration");
  struct Args {
    std::string phantom = "cao";
    std::string size = "640x480";
    std::string difficulty = "real";
    std::string out;
    sim::SimulatorOptions options;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--phantom", a->phantom, "Phantom: cao (airway) or bph (prostate)")
      ->capture_default_str();
  cmd->add_flag("--submerged", a->options.submerged,
                "Under water: attenuation, haze, particles, flat-port refraction");
  cmd->add_option("--frames", a->options.frames, "Number of frames")->capture_default_str();
  cmd->add_option("--fps", a->options.fps, "Frame rate")->capture_default_str();
  cmd->add_option("--size", a->size, "Image size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--seed", a->options.seed, "Seed of the phantom, trajectory and noise")
      ->capture_default_str();
  cmd->add_option("--difficulty", a->difficulty, "Image difficulty: easy, real or hard")
      ->capture_default_str();
  cmd->add_option("--speed", a->options.speed_mm_s, "Forward speed while advancing (mm/s)")
      ->capture_default_str()
      ->check(GreaterThan(0) & LessThan(50));
  cmd->add_option("--calib-images", a->options.calib_images, "Checkerboard images in calib/")
      ->capture_default_str()
      ->check(AtLeast(0) & AtMost(500));
  cmd->add_option("--mesh-spacing", a->options.mesh_spacing_mm,
                  "Edge length of the phantom mesh (mm)")
      ->capture_default_str()
      ->check(AtLeast(0.05) & AtMost(2));
  cmd->add_flag("--motion-blur", a->options.motion_blur, "Average poses across the shutter");
  cmd->add_flag("--depth-png16", a->options.depth_png16,
                "Write 16-bit PNG depth (0.01 mm units) instead of float TIFF");
  cmd->add_flag("--video", a->options.video, "Also write video.mp4");
  cmd->add_flag("--overwrite", a->options.overwrite, "Replace an existing output folder");
  cmd->add_option("--out", a->out, "Output dataset folder")->required();
  cmd->callback([a] {
    sim::SimulatorOptions o = a->options;
    o.phantom = sim::ParsePhantomKind(a->phantom);
    o.difficulty = sim::ParseDifficulty(a->difficulty);
    int w = 0, h = 0;
    char rest = 0;
    if (std::sscanf(a->size.c_str(), "%dx%d%c", &w, &h, &rest) != 2) {
      PERSEUS_THROW_INPUT("simulate: --size: expected WIDTHxHEIGHT such as 640x480, found '{}'",
                          a->size);
    }
    o.width = w;
    o.height = h;
    o.progress = ProgressOptions{};
    o.cancel = &g_simulate_cancel;
    std::signal(SIGINT, OnSimulateSignal);
    std::signal(SIGTERM, OnSimulateSignal);
    const sim::DatasetSummary s = sim::WriteDataset(o, a->out);
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    std::printf(
        "%s: %d frames of the %s phantom, path %.1f mm, closest to the wall %.2f mm, "
        "%.1f s\n",
        s.dir.c_str(), s.frames, a->phantom.c_str(), s.path_length_mm, s.min_clearance_mm,
        s.seconds);
  });
}

}  // namespace perseus::cli

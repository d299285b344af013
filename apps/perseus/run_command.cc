// perseus run — the main job on a user's video: preprocessing, segmentation and depth models,
// dense SLAM, the segmented map and (with a robot log) registration into the robot frame in mm.
// The outputs and their frames are described in perseus/pipeline/pipeline.h.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "commands.h"
#include "perseus/pipeline/pipeline.h"
#include "perseus/pipeline/run_config.h"
#include "perseus/util/check.h"

namespace perseus::cli {
namespace {

// --size: the SLAM grid cells are 8 px.
const CLI::Validator kMultipleOf8(
    [](std::string& value) -> std::string {
      const long v = std::strtol(value.c_str(), nullptr, 10);
      return v % 8 == 0 ? "" : fmt::format("{} is not a multiple of 8", value);
    },
    "MULTIPLE OF 8");

// --prior-holes: a share in [0, 1) (AtLeast(0) first says when it is not a number).
const CLI::Validator kBelowOne(
    [](std::string& value) -> std::string {
      return std::strtod(value.c_str(), nullptr) < 1 ? ""
                                                     : fmt::format("{} is not in [0, 1)", value);
    },
    "< 1");

struct RunArgs {
  pipeline::PipelineOptions options;
  std::string mode = "rgb";
  std::string config;
  std::string circle;
  std::string depth_kind;
  int size = 0;
  int window = 0;
  // Options that are also keys of the run configuration (run.every, run.max_frames,
  // run.threaded): set after the file, and only when given, so the command line wins.
  int every = 1;
  int64_t max_frames = -1;
  bool threaded = false;
  CLI::Option* every_option = nullptr;
  CLI::Option* max_frames_option = nullptr;
  double photometric = -1;
  bool no_global_ba = false;
};

void Run(RunArgs a) {
  pipeline::PipelineOptions& o = a.options;
  // The configuration file first, then the command line on top of it.
  const bool mode_given = !a.mode.empty();
  if (!a.config.empty()) pipeline::ApplyRunConfig(a.config, &o);
  if (mode_given) {
    PERSEUS_CHECK(a.mode == "rgb" || a.mode == "rgbd", "--mode: expected rgb or rgbd, found '{}'",
                  a.mode);
    o.mode = a.mode == "rgb" ? pipeline::SlamMode::kRgb : pipeline::SlamMode::kRgbd;
  }
  if (o.mode == pipeline::SlamMode::kRgb && !o.depth.empty() && !mode_given) {
    o.mode = pipeline::SlamMode::kRgbd;
  }
  if (a.every_option->count() > 0) o.source.every = a.every;
  if (a.max_frames_option->count() > 0) o.source.max_frames = a.max_frames;
  if (a.threaded) o.threaded = true;
  if (!a.depth_kind.empty()) o.depth_kind = pipeline::ParseDepthKind(a.depth_kind, "--depth-kind");
  if (a.size > 0) o.preprocess.output_width = o.preprocess.output_height = a.size;
  if (a.window > 0) o.slam.window = a.window;
  if (a.photometric >= 0) o.slam.photometric_weight = a.photometric;
  if (a.no_global_ba) o.slam.global_ba = false;
  if (a.circle == "none") {
    o.detect_circle = false;
  } else if (!a.circle.empty() && a.circle != "auto") {
    o.preprocess.circle = ParseEndoscopeCircle(a.circle, "--circle");
  }
  const pipeline::RunSummary s = pipeline::RunPipeline(o);
  std::printf("\n%s", pipeline::FormatRunSummary(s).c_str());
}

}  // namespace

void AddRunCommand(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  a->mode.clear();
  pipeline::PipelineOptions& o = a->options;
  CLI::App* cmd =
      app.add_subcommand("run",
                         "The full run on a video: segmentation, depth, dense SLAM, segmented map, "
                         "registration to the robot");
  cmd->add_option("--input", o.input, "Video, image folder, dataset folder or camera")->required();
  cmd->add_option("--camera", o.camera_path, "Calibration of the raw frames (OpenCV YAML)")
      ->required();
  cmd->add_option("--out", o.out_dir, "Output folder (replaced atomically at the end)")->required();
  cmd->add_option("--seg", o.segmentation,
                  "Segmentation: a model card (.yaml) or a folder of label maps (raw geometry)");
  cmd->add_option("--depth", o.depth,
                  "Depth prior: a model card (.yaml) or a folder of depth maps in mm (raw "
                  "geometry); implies --mode rgbd");
  cmd->add_option("--depth-kind", a->depth_kind,
                  "What the depth prior is: model (a learned model's prediction; the default for a "
                  "model card) or measured (a depth sensor, stereo; the default for a folder)");
  cmd->add_option("--depth-scale", o.depth_png_scale_mm, "mm per unit of 16-bit depth PNGs")
      ->capture_default_str()
      ->check(GreaterThan(0));
  cmd->add_option("--mode", a->mode, "rgb (monocular) or rgbd (with the depth prior)");
  cmd->add_option("--robot", o.robot_log, "Robot log base_from_ee (CSV or TUM)");
  cmd->add_option("--handeye", o.handeye, "Hand-eye calibration YAML (ee_from_cam)");
  cmd->add_option("--config", a->config,
                  "Run configuration YAML (perseus config prints every key)");
  cmd->add_option("--size", a->size, "SLAM input size in pixels (multiple of 8; default 384)")
      ->check(GreaterThan(0) & kMultipleOf8);
  cmd->add_option("--circle", a->circle, "Endoscope border: auto (default), none, or CX,CY,R");
  a->every_option = cmd->add_option("--every", a->every, "Use every N-th frame")
                        ->capture_default_str()
                        ->check(GreaterThan(0));
  a->max_frames_option =
      cmd->add_option("--max-frames", a->max_frames, "Stop after this many frames (-1: all)")
          ->check(AtLeast(-1));
  cmd->add_flag("--threaded", a->threaded,
                "Capture/preprocess/models in one thread, SLAM in another (live input)");
  cmd->add_flag("--realtime", o.realtime,
                "Replay a recorded video at its own frame rate, as a live endoscope gives it "
                "(the summary says how far the run fell behind)");
  cmd->add_option("--live-view", o.live_view_port,
                  "Serve the map as it is built at http://127.0.0.1:PORT/ (0: any free port; "
                  "from another machine through ssh -L)")
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--window", a->window, "Frontend window in keyframes (at least 3)")
      ->check(CLI::Range(3, 1000));
  cmd->add_option("--photometric", a->photometric,
                  "Weight of the dense photometric BA term (0: off)")
      ->check(AtLeast(0));
  cmd->add_flag("--no-global-ba", a->no_global_ba, "Skip the global BA at the end");
  cmd->add_option("--prior-noise", o.prior_noise,
                  "Testing: smooth relative noise added to the depth prior (e.g. 0.05)")
      ->check(AtLeast(0));
  cmd->add_option("--prior-scale", o.prior_scale,
                  "Testing: global scale error of the depth prior (e.g. 1.03)")
      ->check(GreaterThan(0));
  cmd->add_option("--prior-holes", o.prior_holes,
                  "Testing: share of the depth prior's pixels made missing, in blobs (e.g. 0.3)")
      ->check(AtLeast(0) & kBelowOne);
  cmd->add_option("--seed", o.prior_seed, "Seed of the prior corruption");
  cmd->add_option("--eval-depth", o.gt_depth,
                  "Ground-truth depth folder (raw geometry): report the keyframe depth error");
  cmd->add_option("--gt-masks", o.gt_masks,
                  "Ground-truth label maps (raw geometry): written rectified to gt_masks/");
  cmd->callback([a] { Run(*a); });
}

}  // namespace perseus::cli

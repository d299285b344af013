// perseus sfm — the structure-from-motion baseline: the frames preprocessed as `perseus run`
// does, reconstructed offline by COLMAP, written as a run folder that `perseus eval` scores the
// same way. The outputs are described in perseus/sfm/sfm.h.
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "perseus/sfm/sfm.h"
#include "perseus/util/check.h"

namespace perseus::cli {
namespace {

struct SfmArgs {
  sfm::SfmOptions options;
  std::string matcher = "sequential";
  std::string circle;
  int size = 0;
};

void Run(SfmArgs a) {
  sfm::SfmOptions& o = a.options;
  o.matcher = sfm::ParseMatcher(a.matcher);
  if (a.size > 0) o.preprocess.output_width = o.preprocess.output_height = a.size;
  if (a.circle == "none") {
    o.detect_circle = false;
  } else if (!a.circle.empty() && a.circle != "auto") {
    o.preprocess.circle = ParseEndoscopeCircle(a.circle, "--circle");
  }
  const sfm::SfmSummary s = sfm::RunSfm(o);
  std::printf("\n%s", sfm::FormatSfmSummary(s).c_str());
}

}  // namespace

void AddSfmCommand(CLI::App& app) {
  auto a = std::make_shared<SfmArgs>();
  sfm::SfmOptions& o = a->options;
  CLI::App* cmd = app.add_subcommand(
      "sfm",
      "Structure-from-motion baseline through COLMAP on the same preprocessed frames, written "
      "as a run folder for `perseus eval`");
  cmd->add_option("--input", o.input, "Video, image folder or dataset folder")->required();
  cmd->add_option("--camera", o.camera_path, "Calibration of the raw frames (OpenCV YAML)")
      ->required();
  cmd->add_option("--out", o.out_dir, "Output folder (replaced atomically at the end)")->required();
  cmd->add_option("--matcher", a->matcher, "COLMAP matcher: sequential or exhaustive")
      ->capture_default_str();
  cmd->add_option("--overlap", o.overlap, "Sequential matcher: images matched after each image")
      ->capture_default_str()
      ->check(GreaterThan(0));
  cmd->add_option("--every", o.source.every, "Use every N-th frame")
      ->capture_default_str()
      ->check(GreaterThan(0));
  cmd->add_option("--max-frames", o.source.max_frames, "Stop after this many frames (-1: all)")
      ->check(AtLeast(-1));
  cmd->add_option("--seg", o.segmentation,
                  "Segmentation: a model card (.yaml) or a folder of label maps (raw geometry)");
  cmd->add_option("--gt-masks", o.gt_masks,
                  "Ground-truth label maps (raw geometry): written rectified to gt_masks/");
  cmd->add_option("--robot", o.robot_log, "Robot log base_from_ee (CSV or TUM): register to it");
  cmd->add_option("--handeye", o.handeye, "Hand-eye calibration YAML (ee_from_cam)");
  cmd->add_option("--size", a->size, "Preprocessed frame size in pixels (as run; default 384)");
  cmd->add_option("--circle", a->circle, "Endoscope border: auto (default), none, or CX,CY,R");
  cmd->add_option("--threads", o.num_threads, "COLMAP threads (0: all cores)")
      ->capture_default_str()
      ->check(AtLeast(0));
  cmd->add_option("--sift-peak-threshold", o.sift_peak_threshold,
                  "SIFT detection threshold (lower finds more features in faint images)")
      ->capture_default_str()
      ->check(GreaterThan(0));
  cmd->add_option("--max-features", o.sift_max_features,
                  "SIFT features kept per frame (matching time grows with its square)")
      ->capture_default_str()
      ->check(GreaterThan(0));
  cmd->add_option("--min-registered", o.min_registered_fraction,
                  "Fail when fewer than this share of the frames register")
      ->capture_default_str()
      ->check(AtLeast(0) & AtMost(1));
  cmd->add_option("--colmap", o.colmap,
                  "COLMAP binary (default: $PERSEUS_COLMAP, else colmap on PATH)");
  cmd->add_flag("--keep-workspace", o.keep_workspace,
                "Keep COLMAP's images, database and models in <out>/colmap");
  cmd->callback([a] { Run(*a); });
}

}  // namespace perseus::cli

// The structure-from-motion baseline (DESIGN §11, issue 9): the same frames as `perseus run`,
// preprocessed the same way (undistortion, crop, size), reconstructed offline by COLMAP
// (feature extraction, sequential or exhaustive matching, incremental mapping; CPU only) with the
// rectified pinhole intrinsics given and held fixed, and converted into the output folder of a
// SLAM run so that `perseus eval` scores both the same way.
//
// COLMAP runs as a separate program (`colmap`, Debian's 3.8 works; PERSEUS never links it): the
// binary is SfmOptions::colmap, else $PERSEUS_COLMAP, else `colmap` on PATH.
//
// Output folder (staged beside it and renamed into place at the end, like `perseus run`; a failed
// reconstruction leaves no folder, only its COLMAP log beside it as <DIR>.colmap.log):
//   trajectory.tum        world_from_cam of every registered frame, at the source frames' times
//   unregistered.txt      the frames COLMAP did not register: frame index, time (s), image name
//   map.ply               the sparse points: colour from COLMAP, label by majority vote of the
//                         masks of the frames that observe the point (0 without segmentation)
//   target.ply [, target_<class>.ply]   the points with a target label, coloured by class
//   keyframes/keyframes.json, masks/    every registered frame as a keyframe view (pose,
//                         rectified intrinsics, label map, and a sparse depth map: the depth of
//                         the frame's own observations splatted over a small disc, 0 elsewhere,
//                         so segmentation precision by re-projection counts a point in a frame
//                         only where that frame observed something at that depth)
//   gt_masks/             ground-truth label maps of the registered frames, rectified (optional)
//   registration.yaml     base_from_slam when a robot log is given (as `perseus run` writes it)
//   timing.csv            per frame: preprocess, segmentation; frame -1: the COLMAP steps, the
//                         conversion and the rest, so the rows sum to the wall time and the
//                         "time per frame after global BA" of `perseus eval` is wall time / frames
//                         (its "before global BA" is only preprocessing and segmentation: SfM
//                         has no online pass; `perseus bench` prints "—" there)
//   summary.json          frames, registered frames, unregistered list, points, timings, ...
//   colmap.log            everything COLMAP printed, with the command lines
//   colmap/               COLMAP's workspace (images, database, models), only with keep_workspace
//
// Frames: with a robot log and hand-eye calibration the trajectory is registered to the robot
// (registration::AlignTrajectoryToRobot, the pipeline's registration) and every output is in mm
// in the robot base frame; otherwise in COLMAP's world frame and arbitrary scale.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "perseus/camera/preprocessor.h"
#include "perseus/io/frame_source.h"
#include "perseus/registration/trajectory_alignment.h"
#include "perseus/util/progress.h"

namespace perseus::sfm {

enum class Matcher { kSequential, kExhaustive };
Matcher ParseMatcher(const std::string& text);  // "sequential" | "exhaustive"; InputError else
const char* MatcherName(Matcher m);

struct SfmOptions {
  std::string input;        // frame source (video, image folder, dataset folder)
  std::string camera_path;  // calibration YAML of the raw frames
  std::string out_dir;
  // Segmentation, as for `perseus run`: a model card (.yaml) or a folder of label maps in the
  // raw frames' geometry (matched by frame index); empty: every point labelled 0.
  std::string segmentation;
  // Optional ground-truth label maps (raw geometry), written rectified to gt_masks/.
  std::string gt_masks;
  // Robot registration (both or neither), as for `perseus run`.
  std::string robot_log;
  std::string handeye;
  // The COLMAP binary; empty: $PERSEUS_COLMAP if set, else `colmap` on PATH.
  std::string colmap;

  FrameSourceOptions source;       // source.every: use every N-th frame
  PreprocessorOptions preprocess;  // the same defaults as `perseus run` (384×384)
  bool detect_circle = true;       // find the endoscope border from the first frame
  Matcher matcher = Matcher::kSequential;
  // Sequential matcher: each image is matched with this many following images.
  int overlap = 10;
  // COLMAP threads (SIFT extraction, matching, mapper); 0: all cores.
  int num_threads = 0;
  // SIFT detection threshold. COLMAP's default 0.0067 is made for natural images; on the
  // realistic phantom rendering (40 frames of 384×384, 0.5 mm apart) it finds 59 features per
  // frame and no initial pair, while 0.0015 finds about 1,900 and registers all 40 frames.
  double sift_peak_threshold = 0.002;
  // The strongest features kept per image (matching time grows with its square).
  int sift_max_features = 4096;
  // The reconstruction fails (error, no output) when the largest model registers fewer than
  // this share of the frames.
  double min_registered_fraction = 0.5;
  // Radius (px) of the disc over which each observation's depth is splatted in the keyframe
  // views' sparse depth maps.
  int depth_splat_radius = 2;
  registration::TrajectoryAlignmentOptions registration = [] {
    registration::TrajectoryAlignmentOptions o;
    o.estimate_time_offset = true;  // as the pipeline: search the video-to-robot clock offset
    return o;
  }();
  bool keep_workspace = false;  // keep COLMAP's workspace in <out>/colmap
  int model_threads = 2;        // segmentation model threads
  ProgressOptions progress;

  // Throws InputError naming the first inconsistent option.
  void Validate() const;
};

struct SfmSummary {
  std::string out_dir;
  std::string colmap;  // the binary that ran
  int frames = 0;      // frames given to COLMAP
  int frames_registered = 0;
  std::vector<int64_t> unregistered;  // frame indices
  int models = 0;                     // models COLMAP produced (the largest is used)
  size_t points = 0;
  size_t target_points = 0;
  double mean_reprojection_error_px = 0;
  double mean_track_length = 0;
  double wall_s = 0;
  double ms_per_frame = 0;  // wall time / frames: SfM's "time per frame after BA"
  double s_preprocess = 0, s_segmentation = 0, s_features = 0, s_matching = 0, s_mapping = 0,
         s_conversion = 0;
  bool metric = false;
  std::string frame;  // "robot base (mm)" or "COLMAP (arbitrary units)"
  bool registered = false;
  registration::TrajectoryAlignment registration;
  std::vector<std::string> class_names;
  std::vector<std::string> warnings;
};

// The COLMAP binary RunSfm would use (see SfmOptions::colmap). Throws InputError with one line
// saying how to install COLMAP when there is none.
std::string FindColmap(const std::string& colmap_option);

// Runs the whole reconstruction. Throws InputError for bad inputs and a missing COLMAP, and
// Error when a COLMAP step fails (naming the step and the log) or too few frames register.
SfmSummary RunSfm(const SfmOptions& options);

// The table printed at the end of `perseus sfm`.
std::string FormatSfmSummary(const SfmSummary& summary);

}  // namespace perseus::sfm

// A whole PERSEUS run (DESIGN §1): frames → preprocessing → dense SLAM (with the depth model's
// prior on its keyframes in RGB-D mode) → segmentation of the keyframes → segmented map →
// registration to the robot → outputs. Both models run only where needed: on the frames SLAM
// makes keyframes (the motion filter skips most frames), not on every frame.
//
// Two ways to run the same stages:
//   sequential  one loop, deterministic (files, tests, benchmarks);
//   threaded    capture + preprocessing in one thread, SLAM (and the depth model on its new
//               keyframes) in the caller's, joined by a bounded queue (live input; the 2 cores
//               work in parallel).
// Both produce the same map: SLAM itself always processes frames in order. Either can serve the
// live view while it streams (live_view_port; pipeline/live_view.h), which changes nothing in
// the outputs.
//
// Output folder (written into a staging folder beside it and renamed into place at the end, so an
// interrupted run leaves no half-written output; the folder layout is what `perseus eval` reads):
//   map.ply, target.ply [, target_<class>.ply]   segmented map (mm in the robot base frame when
//                                                registered; SLAM frame otherwise)
//   map.png                                      a picture of the map: the lumen opened along
//                                                its length, target classes in colour, the
//                                                keyframes' camera path (mapping/map_picture.h)
//   keyframes.png                                six keyframes: the frame, its segmentation,
//                                                its depth after BA
//   map.html                                     the map in 3D in the browser: turn it, hide
//                                                layers, measure between two points
//                                                (mapping/map_viewer.h; needs libjs-three)
//   trajectory.tum                               every frame's world_from_cam, same frame
//                                                (SLAM's, through the one similarity)
//   trajectory_corrected.tum                     the same with the scale drift against the
//                                                robot removed: the poses the map and the
//                                                keyframes are placed with (when registered)
//   keyframes/keyframes.json [, keyframes/depth/]  keyframe poses, intrinsics, depths
//   masks/NNNNNN.png                             keyframe label maps (rectified geometry)
//   registration.yaml                            base_from_slam (4×4 similarity), RMSE, inliers,
//                                                clock offset (when a robot log is given)
//   registration.png                             its picture: the camera paths, each pose's
//                                                distance to the robot's camera, the scale drift
//                                                (registration/registration_picture.h)
//   scale_drift.csv                              the scale along the trajectory against the
//                                                robot (knots: t_s, sigma, mm per unit)
//   timing.csv                                   frame,t_ns,phase,ms (perseus/eval/timing.h)
//   frames.csv                                   per frame: status ok/lost, keyframe, motion
//                                                filter flow, confident share, ms, reason
//   summary.json                                 every number of the run
//   report.html                                  the summary, the warnings and both pictures
//                                                on one page, a link to map.html
//                                                (pipeline/report.h)
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "perseus/camera/preprocessor.h"
#include "perseus/io/frame_source.h"
#include "perseus/mapping/map_viewer.h"
#include "perseus/mapping/segmented_map.h"
#include "perseus/registration/scale_drift.h"
#include "perseus/registration/trajectory_alignment.h"
#include "perseus/slam/slam.h"
#include "perseus/util/progress.h"

namespace perseus::pipeline {

enum class SlamMode { kRgb, kRgbd };

// The pipeline searches the video-to-robot clock offset by default (±250 ms).
inline registration::TrajectoryAlignmentOptions DefaultRegistrationOptions() {
  registration::TrajectoryAlignmentOptions o;
  o.estimate_time_offset = true;
  return o;
}

struct PipelineOptions {
  std::string input;        // frame source (video, image folder, dataset folder, camera)
  std::string camera_path;  // calibration YAML of the raw frames
  // Segmentation: a model card (.yaml) or a folder of label maps in the raw frames' geometry
  // (matched by frame index); empty: no segmentation (every point labelled 0).
  std::string segmentation;
  // Depth prior (RGB-D mode): a model card or a folder of depth maps (TIFF mm or 16-bit PNG
  // with depth_png_scale_mm) in the raw frames' geometry, matched by frame index.
  std::string depth;
  double depth_png_scale_mm = 0.01;
  // What the depth prior is (slam::DepthPriorKind); unset: a model card's output is a model's,
  // a folder of depth maps a measurement (a depth sensor, stereo, a simulator's ground truth).
  // Give kModel for a folder of precomputed model predictions.
  std::optional<slam::DepthPriorKind> depth_kind;
  SlamMode mode = SlamMode::kRgb;
  // Robot registration: both or neither.
  std::string robot_log;
  std::string handeye;
  std::string out_dir;
  // Optional ground-truth label maps in the raw geometry (e.g. a simulated dataset's mask/):
  // the keyframes' maps are written rectified to gt_masks/ for evaluation.
  std::string gt_masks;
  // Optional ground-truth depth maps in the raw geometry (mm): the keyframes' depth is scored
  // against them (RunSummary::keyframe_depth_error).
  std::string gt_depth;
  // Testing RGB-D mode without a learned model: the depth prior is multiplied by prior_scale and
  // by a smooth relative noise field of standard deviation prior_noise, and the share prior_holes
  // of its valid pixels is missing in blobs (sim::CorruptDepth, seeded per frame).
  double prior_noise = 0.0;
  double prior_scale = 1.0;
  double prior_holes = 0.0;
  uint64_t prior_seed = 1;

  FrameSourceOptions source;
  PreprocessorOptions preprocess;
  // Detect the endoscope's circular border from the first frames (when preprocess.circle is
  // not given).
  bool detect_circle = true;
  slam::SlamOptions slam;
  mapping::SegmentedMapOptions map;
  // In RGB (monocular) mode these replace their fields of `map`: without a depth prior the
  // keyframes' depths disagree more with one another, and the visibility test and the looser
  // parallax that pay in RGB-D mode cost the BPH maps there (`perseus bench` RGB, 3° and no
  // visibility test → 2.5° → 2.5° with it: Chamfer 0.647/1.681/1.178 → 0.689/1.721/1.660 →
  // 0.767/1.929/1.801 mm on bph-1 / bph-2 / bph-sub; the CAO maps within ±0.01 mm).
  struct RgbModeMap {
    double min_parallax_deg = 3.0;
    int visibility_neighbours = 0;
  } map_in_rgb_mode;
  // The map options a run in `mode` uses.
  mapping::SegmentedMapOptions MapOptionsFor(SlamMode mode) const;
  // map.html, the map in 3D in the browser (mapping/map_viewer.h); max_points 0: not written.
  mapping::MapViewerOptions viewer;
  // ≥ 0: serve the live view on 127.0.0.1 at this port while the run streams (0: any free port;
  // pipeline/live_view.h). −1: none.
  int live_view_port = -1;
  // Read the frames no faster than their timestamps: a recorded video replayed as a live
  // endoscope would give it (RunSummary::realtime_lag_ms says whether the run kept up).
  bool realtime = false;
  // In RGB (monocular) mode this replaces its field of `slam`: each grid cell's target is its
  // centre's prediction plus the mean correction of its kept pixels
  // (slam::CorrespondenceOptions::cell_mean_correction), which stops the cells that are only
  // partly kept at the border of the other view from shortening forward motion. SLAM's benchmark
  // (slam/README.md, twentieth session), RGB, without → with: 1.301/1.009/0.822/2.175/3.725 →
  // 1.165/0.843/0.693/2.283/4.006% of the path (cao1/2/3, bph1/2; on BPH the steady drift
  // falls and the step at the bladder neck, where the scale is not observed, comes out larger).
  // `perseus bench --modes rgb`: trajectory ATE 1.036/0.699/0.972/1.231/2.246/2.798 →
  // 0.788/0.580/0.792/0.831/1.743/1.761 mm, Chamfer 0.330/0.356/0.323/0.647/1.681/1.178 →
  // 0.328/0.355/0.317/0.462/1.137/0.512 mm (cao-1/2/3, bph-1/2, bph-sub). RGB-D keeps `slam`'s
  // (off: with the learned depth model its trajectories were worse).
  // And targets within border_px working pixels of the other view's border have no confidence
  // (slam::CorrespondenceOptions::border_px; `slam`'s 1 in RGB-D): the outer cells' flow is what
  // falls short of the motion (slam/README.md). SLAM's benchmark, RGB, with the cell correction,
  // 1 → 8: 1.165/0.843/0.693/2.283/4.006 → 1.012/0.835/0.709/1.791/3.554% of the path (4 and 12
  // on cao1: 1.063, 1.125); `perseus bench --modes rgb`, trajectory ATE
  // 0.788/0.580/0.792/0.831/1.743/1.761 → 0.622/0.597/0.711/1.002/1.934/1.616 mm (docs/results.md).
  struct RgbModeSlam {
    bool cell_mean_correction = true;
    double border_px = 8.0;
  } slam_in_rgb_mode;
  // The SLAM options a run in `mode` uses.
  slam::SlamOptions SlamOptionsFor(SlamMode mode) const;
  registration::TrajectoryAlignmentOptions registration = DefaultRegistrationOptions();
  // After the one similarity, the scale drift along the trajectory against the robot
  // (registration/scale_drift.h); each keyframe's points and depth follow their own similarity.
  registration::ScaleDriftOptions scale_drift;
  // With a robot log: after the global BA, the robot's camera positions (through a first
  // similarity) join the BA as position priors (slam::Slam::RefineWithPositions), so that the
  // trajectory's and the depths' scale follow the robot along the way; the registration and the
  // scale drift are then fitted to the refined trajectory.
  struct RobotRefinement {
    bool enabled = true;
    // In RGB (monocular) mode as well. Off by default: there the scale wanders by tens of
    // percent and one refinement from SLAM's own state leaves the depths behind the positions
    // (`perseus bench` RGB, without → with: trajectory ATE 1.258/1.001/1.114/1.211/2.878/2.787 →
    // 0.379/0.190/0.273/0.521/0.890/0.634 mm, but segmentation precision 98.8/96.6/97.3/97.1/
    // 99.0/98.0 → 95.4/95.3/95.8/94.8/88.3/92.8% and Chamfer worse on four of six; starting it
    // from the keyframes moved to the robot's positions with their depth rescaled by the local
    // scale was no better: cao-1 / bph-2 segmentation precision 96.8 / 83.5%).
    bool in_rgb_mode = false;
    double robot_noise_mm = 0.25;  // per axis, one sample of the robot-held camera's position
    // Each keyframe's position: a line fitted to the log's samples within ± this
    // (registration::SmoothedRobotCameraPosition), its σ robot_noise_mm / √samples.
    double smoothing_half_window_s = 0.15;
    slam::PositionRefinementOptions slam;
  } robot_refinement;
  int model_threads = 2;
  bool threaded = false;
  size_t queue_capacity = 8;
  ProgressOptions progress;

  // Throws InputError naming the first inconsistent option.
  void Validate() const;
  // The part of Validate that does not need the inputs: the settings a run configuration file
  // gives (run_config.h).
  void ValidateSettings() const;
};

struct RunSummary {
  std::string out_dir;
  // "model" or "measured" (PipelineOptions::depth_kind as resolved); empty in RGB mode.
  std::string depth_kind;
  // Where the depth prior came from: the model card's name, or the folder of depth maps; empty
  // in RGB mode.
  std::string depth_source;
  int frames = 0;
  int frames_lost = 0;
  int keyframes = 0;
  int restarts = 0;
  size_t points = 0;
  size_t target_points = 0;
  double wall_s = 0;
  double fps = 0;  // frames / wall time, whole run
  // frames / wall time of the streaming phase (reading, preprocessing, depth, tracking; with
  // `threaded` the first three overlap tracking): the live rate, before the global BA, the
  // segmentation of the keyframes and the map.
  double live_fps = 0;
  double ms_per_frame_before_global_ba = 0;  // online work per frame
  double ms_per_frame_after_global_ba = 0;   // including the global BA
  double global_ba_s = 0;
  double robot_refinement_s = 0;  // 0: not run
  double ms_preprocess = 0, ms_depth = 0, ms_track = 0, ms_segmentation = 0, ms_mapping = 0;
  // Median relative error of the keyframes' grid depth against gt_depth (NaN without it): as
  // estimated in metric runs, after the median ratio gt / estimate (depth_error_scale) in
  // arbitrary-scale runs. keyframe_depth_error_after_scale is always after that ratio: in RGB-D
  // mode it separates the shape of the depth from the scale the map took from its prior.
  double keyframe_depth_error = std::nan("");
  double keyframe_depth_error_after_scale = std::nan("");
  double depth_error_scale = 1.0;
  // The depth model runs only on the frames SLAM makes keyframes: how many, and the indices of
  // those whose prior was mostly invalid and was dropped.
  int depth_frames = 0;
  std::vector<int64_t> depth_invalid_frames;
  bool metric = false;  // map in mm (RGB-D prior or robot registration)
  std::string frame;    // "robot base (mm)", "SLAM (mm)", "SLAM (arbitrary units)"
  bool registered = false;
  registration::TrajectoryAlignment registration;
  bool scale_drift_corrected = false;
  registration::ScaleDrift scale_drift;
  std::vector<std::string> class_names;  // index = label
  bool viewer_written = false;           // map.html
  // With PipelineOptions::realtime: how long after its timestamp the last frame, and the latest
  // of all, was taken up by SLAM (ms). A run that keeps up stays within a frame or two.
  bool realtime = false;
  double realtime_lag_ms = 0, max_realtime_lag_ms = 0;
  std::string live_view_url;  // where the live view was served (empty: none)
  int live_view_maps = 0;     // maps it published
  std::vector<std::string> warnings;
};

RunSummary RunPipeline(const PipelineOptions& options);

// "model" or "measured" (PipelineOptions::depth_kind); anything else is an error naming `what`
// (the option or the file and key it came from).
slam::DepthPriorKind ParseDepthKind(const std::string& text, const std::string& what);

// The table printed at the end of `perseus run`, and a line saying where the outputs are.
std::string FormatRunSummary(const RunSummary& summary);
// The table alone.
std::string FormatRunSummaryTable(const RunSummary& summary);

}  // namespace perseus::pipeline

// Correspondence for an edge i→j (DESIGN §6): for every grid pixel of keyframe i, a target
// position in keyframe j (grid pixels) and a per-axis confidence in [0, 1]. This replaces
// DROID-SLAM's learned update operator; any estimator returning (target, confidence) plugs in
// behind CorrespondenceEstimator.
//
// The default, FlowCorrespondence, is geometry-guided dense flow:
//   1. predict, for every pixel of i at the working resolution, its position in j from the current
//      poses and i's inverse depth (bilinearly upsampled from the grid);
//   2. warp j into i's view by that prediction (only a small residual motion remains: the zoom of
//      forward motion in a tube is gone);
//   3. measure the residual with OpenCV's DIS (patch mean-normalised for the moving light);
//   4. compose: target(x) = prediction(x + residual(x)), averaged over each grid cell (or, with
//      cell_mean_correction, the cell centre's prediction plus the mean of target(x) −
//      prediction(x)).
// Confidence per working pixel: forward–backward consistency of the residual flow, photometric
// agreement after warping (local-mean removed, robust to the light fall-off), valid-pixel masks
// of both frames, saturated specular highlights, and the image border; per axis it is further
// scaled by the local image gradient along that axis (flow is only measured where the image
// varies).
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "perseus/geometry/se3.h"
#include "perseus/slam/dense_ba.h"

namespace perseus::slam {

struct CorrespondenceOptions {
  // Working-resolution pixels per grid pixel (grid 48 → working 192 at the default 4).
  int work_stride = 4;
  // OpenCV DIS preset: 0 ultrafast, 1 fast, 2 medium (medium: 0.25 px one frame apart, 3 ms).
  int dis_preset = 2;
  // Overrides of the preset's DIS parameters (-1: the preset's): the finest pyramid level (0 =
  // the working resolution), the patch size, its stride, gradient-descent iterations per patch
  // and variational refinement iterations.
  int dis_finest_scale = -1;
  int dis_patch_size = -1;
  int dis_patch_stride = -1;
  int dis_gradient_descent_iterations = -1;
  int dis_variational_iterations = -1;
  // Patch mean normalisation (the light moves with the camera).
  bool mean_normalization = true;
  // > 0: the flow runs on each image divided by its own Gaussian-blurred self (sigma in working
  // pixels, inside the valid mask), which removes the smooth gain fields that change between two
  // views of the same tissue — the tip light's fall-off with distance, vignetting, exposure — and
  // would otherwise bias the patch search along their gradients. 0: the gray image as it is.
  // (Benchmark, 2026-12-15, RGB ATE % of path cao1/2/3 bph1/2: 0 → 16: 2.57/1.44/1.26/4.97/6.03
  // → 1.73/1.11/1.08/3.22/3.08; RGB-D SE3 mm 0.25/0.38/0.33/0.53/1.17 → 0.22/0.25/0.24/0.40/0.62;
  // sigma 8 and 32 on cao1 RGB: 1.77 and 1.99%. The photometric term on the normalised image
  // too was worse: cao1 3.45%.)
  double flow_normalization_sigma = 16.0;
  // > 0: before the flow, undo the light's inverse-square fall-off at the current geometry (each
  // image linearised with this display gamma, times the squared distance of its points from the
  // camera, re-encoded; j's then normalised in i's view). The fall-off is a brightness pattern
  // that moves with the camera and pulls the flow towards zero motion, which shortens the
  // trajectory (slam/README.md, "Where the short trajectory comes from"). 0: off, the default
  // here; SlamOptions::backend_light_falloff_gamma turns it on for the backend only. Applied
  // everywhere at 2.2 (the usual video encoding; the simulator renders with 1.8) this module's
  // benchmark improved on the three CAO sequences (RGB 1.77/0.997/0.990 → 1.64/0.904/0.924% of the
  // path, RGB-D Sim3 0.147/0.104/0.092 → 0.111/0.086/0.069 mm) but not on BPH (RGB 3.27/3.28 →
  // 5.46/5.38%, RGB-D 0.253/0.590 → 0.609/0.501 mm).
  double light_falloff_gamma = 0.0;
  // Gaussian blur (working pixels) of the squared-distance fields: unblurred, their steps at depth
  // edges are patterns fixed to the current geometry, which hold the flow to the prediction
  // (bph1 with the exact prior lost its shape: ATE 1.51 mm).
  double light_falloff_blur = 4.0;
  // A cell's target: false, the mean of its kept pixels' targets; true, the prediction of its
  // centre plus the mean of its kept pixels' corrections (target − own prediction). Where only
  // part of a cell is kept (its pixels leave j's view, fail the forward–backward check, ...) the
  // mean target lies on the kept side of the cell, and near the border of j that side is the
  // inner one, which shortens forward motion: with the exact depth as prior the trajectory's
  // scale error (ground truth / estimate) goes from 1.0130 to 1.0110 on cao1 and 1.0452 to
  // 1.0363 on bph1 (SE3 ATE 0.248 → 0.209 and 0.494 → 0.420 mm). Not the default: with the
  // learned demo models `perseus bench`'s RGB-D trajectories came out worse on five of six
  // sequences (ATE 0.184/0.265/0.165/0.218/0.354/0.810 → 0.208/0.262/0.184/0.271/0.368/0.861 mm).
  bool cell_mean_correction = false;
  // Measure the backward residual flow too and drop pixels whose round trip misses by more than
  // fb_threshold_px (working pixels).
  bool forward_backward = true;
  double fb_threshold_px = 1.0;
  // Photometric agreement: weight exp(-(d/sigma)²) of the local-mean-removed intensity difference
  // after warping (gray levels).
  double photometric_sigma = 16.0;
  // Local-mean window for the photometric check (working pixels, odd).
  int local_mean_window = 9;
  // Pixels at or above this gray level in either frame are specular highlights.
  int specular_threshold = 250;
  // The photometric term skips pixels with a pixel darker than this gray level within
  // dark_radius working pixels (0 = off; pixels outside the valid mask do not count): the edge
  // of the unlit far lumen is where the light fades below the sensor's floor, a brightness edge
  // that moves with the camera rather than with the tissue. SlamOptions::photometric_dark_level_rgb
  // sets it for RGB mode (slam/README.md, sixteenth session).
  int dark_level = 0;
  int dark_radius = 2;
  // Targets closer than this to j's border (working pixels) get no confidence.
  double border_px = 1.0;
  // Per-axis gradient weight g / (g + gradient_floor), g = mean squared gradient of i's cell
  // along the axis ((gray levels / working px)²).
  double gradient_floor = 1.0;

  bool Check() const;
};

// One keyframe's data for correspondence, at the working resolution.
struct CorrespondenceFrame {
  cv::Mat gray;   // CV_8U
  cv::Mat flow;   // CV_8U, what the flow sees: gray, or gray normalised (flow_normalization_sigma)
  cv::Mat valid;  // CV_8U, non-zero = valid pixel (all valid if empty)
  cv::Mat local;  // CV_32F, gray minus its local mean
  cv::Mat grad_x2;  // CV_32F grid size: mean squared x gradient per grid cell
  cv::Mat grad_y2;  // CV_32F grid size
};

// bgr: the SLAM input image (CV_8UC3 or CV_8UC1) of size grid × stride for any stride;
// valid: CV_8U mask of the same size or empty.
CorrespondenceFrame MakeCorrespondenceFrame(const cv::Mat& image, const cv::Mat& valid,
                                            const GridCamera& grid,
                                            const CorrespondenceOptions& options);

// The photometric image of a keyframe for the dense direct term of BA: the local-mean-removed
// intensity at the working resolution, its gradients, and as residual pixels every `step`-th
// valid pixel whose squared gradient is at least min_gradient2 (gray levels² / px²), excluding
// specular highlights.
PhotometricImage MakePhotometricImage(const CorrespondenceFrame& frame, const GridCamera& grid,
                                      const CorrespondenceOptions& options,
                                      double min_gradient2 = 4.0, int step = 1);

// The measurement of one edge (what BA consumes).
struct EdgeMeasurement {
  std::vector<Eigen::Vector2f> target;  // grid pixels in j, per grid pixel of i
  std::vector<Eigen::Vector2f> weight;  // per-axis confidence in [0, 1]
  // Share of grid pixels with confidence > 0.5 (tracking quality).
  double confident_fraction = 0;
};

// The residual flows (forward and backward, working resolution) of one edge's search, kept to
// start the search of a similar edge from them: the next frame tracked against the same
// keyframe, whose prediction errs much as this one's did.
struct ResidualFlow {
  cv::Mat forward, backward;
  void Clear() {
    forward.release();
    backward.release();
  }
};

class CorrespondenceEstimator {
 public:
  virtual ~CorrespondenceEstimator() = default;
  // Edge i→j from the current estimate of the geometry (poses world_from_cam and i's inverse
  // depth on the grid). The residual flow is searched from zero, or, with `warm_start` holding
  // flows of the working size, from those; `warm_start` then holds this search's flows. Not
  // thread-safe: use one estimator per thread.
  virtual EdgeMeasurement Estimate(const CorrespondenceFrame& frame_i,
                                   const CorrespondenceFrame& frame_j, const SE3& world_from_cam_i,
                                   const SE3& world_from_cam_j, const float* inv_depth_i,
                                   ResidualFlow* warm_start = nullptr) = 0;
};

std::unique_ptr<CorrespondenceEstimator> CreateFlowCorrespondence(
    const GridCamera& grid, const CorrespondenceOptions& options);

// The targets that the geometry alone predicts (no image): π(R p̄ + ρ t) per grid pixel, NaN where
// the point is behind or too close. Also the frame distance of DESIGN §6 / Appendix A.
std::vector<Eigen::Vector2f> PredictTargets(const GridCamera& grid, const SE3& world_from_cam_i,
                                            const SE3& world_from_cam_j, const float* inv_depth_i);

// Mean induced-flow magnitude (grid pixels) from i to j, mixing the full motion (weight beta) and
// the translation-only motion (1 − beta); `invalid_distance` when under 75% of the pixels project
// validly.
double FrameDistance(const GridCamera& grid, const SE3& world_from_cam_i,
                     const SE3& world_from_cam_j, const float* inv_depth_i, double beta = 0.3,
                     double invalid_distance = 1000.0);

}  // namespace perseus::slam

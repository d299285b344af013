// The dense SLAM system (DESIGN §6): motion filter → frontend (keyframes, factor graph, windowed
// dense BA) → backend (global BA when the stream ends) → trajectory filler (every frame's pose).
//
// Frames are preprocessed SLAM input (rectified pinhole camera, BGR 8-bit, size a multiple of the
// grid stride), optionally with a depth prior in mm (CV_32F, 0 or NaN = missing) and a valid-pixel
// mask. Internally the map lives at a normalised scale (mean inverse depth about 1); `scale_mm()`
// converts it to millimetres where a depth prior fixed it (RGB-D mode), otherwise the map's scale
// is arbitrary (monocular) and outputs are in SLAM units.
//
// Sequential mode (default) processes each frame inside Track(), deterministically. Threaded mode
// queues frames to a worker thread (live input); Finish() drains the queue.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "perseus/camera/camera_model.h"
#include "perseus/geometry/trajectory.h"
#include "perseus/slam/correspondence.h"
#include "perseus/slam/dense_ba.h"

namespace perseus::slam {

// What an RGB-D run's depth prior is. A learned model's prediction (kModel) has its scale flicker
// by a few percent from frame to frame and its shape off where the image misleads it; a
// measurement (kMeasured: a depth sensor, stereo, the simulator's ground truth with noise added)
// has noise around the right shape and one scale. They want different treatment in BA
// (SlamOptions::measured_prior).
enum class DepthPriorKind { kModel, kMeasured };

// The SlamOptions a measured depth prior runs with in place of the model's (see each field of
// SlamOptions). On this module's benchmark (slam/README.md, "Seventeenth session"), the model's
// settings → these, SE3 ATE with the prior corrupted (5% smooth noise, 3% scale error):
// 0.463/0.501/0.416/0.262/0.711 → 0.394/0.437/0.379/0.257/0.450 mm (cao1/2/3, bph1/2); with the
// exact ground truth 0.121/0.140/0.109/0.219/0.658 → 0.139/0.109/0.100/0.176/0.253 mm; and the
// frontend at the flow-only rate. With the learned depth model, `perseus bench`'s maps need the
// photometric term in the frontend (SlamOptions::photometric_in_frontend).
struct MeasuredPriorOptions {
  // The prior's shape is right: the photometric term, biased by the light that moves with the
  // camera, only in the global BA, and not beside the unlit lumen
  // (CorrespondenceOptions::dark_level).
  bool photometric_in_frontend = false;
  int dark_level = 8;
  // One scale for the whole run: no per-keyframe rescaling.
  double prior_scale_freedom = 0.0;
  bool Check() const {
    return dark_level >= 0 && dark_level <= 255 && prior_scale_freedom >= 0 &&
           prior_scale_freedom <= 1;
  }
};

struct SlamOptions {
  // Grid stride: input pixels per depth-grid pixel (8: 48×48 for 384×384 input).
  int stride = 8;
  CorrespondenceOptions correspondence;

  // Motion filter: a frame becomes a keyframe when its mean flow from the last keyframe exceeds
  // this (grid pixels; DROID 2.4).
  double motion_threshold = 2.4;
  // Frame tracking against the last keyframe: correspondence passes and motion-only BA
  // iterations per pass.
  int tracking_passes = 1;
  int tracking_iterations = 3;
  // A frame also becomes a keyframe when its confident fraction against the last keyframe falls
  // below this (appearance changes faster than the flow grows: zoom, light), before it is lost.
  // At 0.35 the BPH phantoms' keyframes came so late that the next frame could not be tracked
  // against them (15 frames lost and a restart about every 62 frames); at 0.5 none is lost and
  // the CAO phantoms, whose correspondences stay confident, are unchanged.
  double keyframe_confidence = 0.5;
  // A frame whose mean squared image gradient (gray levels² / px² at working resolution) is below
  // this is unusable (black, heavily blurred) and reported lost.
  double min_gradient_energy = 2.0;

  // Frontend.
  int warmup_keyframes = 8;    // initialise once this many keyframes exist
  int warmup_edge_radius = 3;  // warm-up edges between all pairs up to this far apart
  int warmup_updates = 8;
  int window = 25;             // keyframes optimised by the frontend
  int forced_neighbours = 2;   // edges to this many previous keyframes, always
  int max_new_edge_pairs = 3;  // proximity edge pairs added per new keyframe (both directions)
  double proximity_distance = 16.0;  // frame distance for proximity edges (grid px)
  int suppression_radius = 1;        // no two proximity edges of a keyframe this close in index
  int updates_per_keyframe = 2;      // one update = new correspondences + ba_iterations of BA
  int ba_iterations = 2;
  // Ageing: an edge's correspondence is re-measured in its first this-many updates (as the
  // geometry improves), then frozen and reused by every later BA while both keyframes are in the
  // window (DROID re-measures for 20 updates on a GPU; on a CPU flow is the budget).
  int reestimate_updates = 2;
  double keyframe_removal_distance = 1.0;  // remove a keyframe closer than this to both
                                           // neighbours (grid px)
  double frame_distance_beta = 0.3;
  // Tracking quality: a new keyframe with fewer confident correspondences than this (fraction of
  // the grid, best edge) is rejected and its frame reported lost.
  double min_confident_fraction = 0.15;
  // After this many consecutive lost frames the frontend restarts a new map segment.
  int max_lost_before_restart = 15;

  DenseBAOptions frontend_ba;  // DROID frontend damping (defaults)
  DenseBAOptions backend_ba = BackendBADefaults();

  // Backend (global BA at Finish()).
  bool global_ba = true;
  double backend_proximity_distance = 22.0;
  int backend_suppression_radius = 3;
  int backend_edges_per_keyframe = 8;  // cap: this × number of keyframes
  int backend_rounds = 3;              // correspondence refinement + BA rounds
  int backend_ba_iterations = 4;
  // The correspondence of the backend rounds and of the trajectory filler undoes the light's
  // fall-off at this display gamma (CorrespondenceOptions::light_falloff_gamma; 0: as the
  // frontend), where the keyframes' depths have settled. Benchmark (2026-12-18, RGB-D, 0 → 2.2):
  // ATE Sim3 0.147/0.104/0.092/0.253/0.590 → 0.112/0.085/0.076/0.180/0.568 mm (cao1-3, bph1-2);
  // RGB 1.77/0.997/0.990/3.27/3.28 → 1.87/1.04/0.94/3.08/3.39% of the path.
  double backend_light_falloff_gamma = 2.2;

  // Non-keyframe poses: SE3 interpolation, then motion-only BA against both neighbours.
  bool refine_non_keyframes = true;
  int non_keyframe_iterations = 4;

  // Threads for the work at Finish() that splits by edge or by frame: the global BA's
  // correspondences and the non-keyframe refinement, each thread with its own flow estimator.
  // The results do not depend on it (every item is independent).
  int finish_threads = 2;
  // Threads for the frontend's edge measurements of one update (likewise independent).
  int frontend_threads = 2;

  // Dense direct photometric term in BA (0 = off, flow correspondences only): weight per
  // residual (gray levels², × confidence scale), residual pixels with squared gradient ≥
  // photometric_min_gradient2 on every photometric_step-th pixel of the working resolution.
  // On the realistic benchmark phantoms (slam/README.md) 0.03 beats flow alone on 4 of 5
  // sequences in RGB mode (mean ATE 2.7% of the path against 3.2%) and in RGB-D mode (Sim3 ATE
  // 0.06–0.50 mm against 0.12–0.79 mm on four; bph2 0.95 against 0.81); 0.1 was worse on cao1.
  double photometric_weight = 0.03;
  double photometric_min_gradient2 = 4.0;
  int photometric_step = 2;
  // The term in the frontend's BA too, or only in the global BA: with depth priors (RGB-D) and
  // without (RGB). In RGB mode a new keyframe's depth is still rough in the frontend, and this
  // module's benchmark (slam/README.md, sixteenth session) gains on every sequence without it
  // there (RGB ATE 1.75/1.04/0.96/2.95/3.84 → 1.40/1.00/0.87/2.40/3.80% of the path, cao1/2/3,
  // bph1/2), and the frontend runs at the flow-only rate. In RGB-D mode with the learned depth
  // model, `perseus bench`'s maps are better with it (without: Hausdorff on bph-2 4.8 → 7.6 mm,
  // coverage on bph-1 49.6 → 48.4%), though with the benchmark's corrupted true depth the
  // trajectory is better without (bph2 Sim3 ATE 0.688 → 0.396 mm): a measured prior runs
  // without (MeasuredPriorOptions).
  bool photometric_in_frontend = true;
  bool photometric_in_frontend_rgb = false;
  // CorrespondenceOptions::dark_level for the photometric images of keyframes without a depth
  // prior (RGB); those with one take correspondence.dark_level (0, off). This module's benchmark,
  // RGB, the term in the global BA only, 0 → 8: 1.40/1.00/0.87/2.40/3.80 →
  // 1.39/0.98/0.85/2.12/3.86% of the path. In RGB-D mode 8 lowers the Sim3 ATE of that benchmark
  // on all five sequences (the term in the global BA only; bph2 0.396 → 0.266 mm), but with the
  // term in the frontend too it broke bph-1's map in `perseus bench` (Chamfer 0.19 → 0.69 mm).
  int photometric_dark_level_rgb = 8;

  // RGB-D: weight of the depth prior inside BA (α at normalised scale).
  double prior_weight = 0.05;
  // RGB-D: how the prior's weight varies with depth over a keyframe
  // (DenseBAOptions::prior_relative_exponent; 0 = one weight, 2 = pixels beyond the median
  // depth held to a relative error). 2 against 0: `perseus bench` RGB-D with the demo models,
  // Hausdorff 3.09/2.75/4.56/6.10/7.95/9.39 → 3.18/2.76/2.70/4.39/8.26/11.19 mm, segmentation
  // precision bph-2 93.3 → 95.3% (bph-1 97.7 → 95.1%); this module's benchmark, keyframe depth
  // after one scale bph1 3.04 → 2.51%, cao1 2.52 → 2.30% (slam/README.md). 1 was in between.
  double prior_relative_exponent = 2.0;
  // RGB-D: how far each keyframe's prior may be rescaled towards the scale its BA depth has
  // (0: the prior as given; 1: fully free, which leaves only the gauge to the priors). A learned
  // model's scale flickers by a few percent from frame to frame, more than the flow between
  // neighbouring keyframes disagrees with; before each BA the prior of keyframe k is multiplied
  // by c_k = 1 + f (r_k − 1), r_k the least-squares ratio of its current inverse depth to the
  // prior (block-coordinate descent on the prior term plus a Gaussian penalty on c_k). With the
  // demo depth model on `perseus bench`'s six RGB-D runs 0.5 against 0: trajectory ATE equal or
  // lower on all six (cao-1 0.214 → 0.184 mm, bph-sub 0.869 → 0.810), registration RMSE lower on
  // four; 0.3 and 0.8 were each worse somewhere. A measured prior runs with 0
  // (MeasuredPriorOptions).
  double prior_scale_freedom = 0.5;
  // RGB-D: before each BA of the global BA, fuse each keyframe's prior with the priors of up to
  // this many keyframes before and after it, transferred through the current geometry (0 = off):
  // a depth model's (or sensor's) errors differ from view to view, BA ties each keyframe's depth
  // only to its own prior, and the fused prior averages them. On this module's benchmark (prior
  // with 5% smooth noise per frame) the keyframe depth error after scale goes from 3.3–4.0% to
  // 2.5–3.0% (slam/README.md). In the frontend as well (prior_fusion_in_frontend) it costs
  // 4–11 ms per frame on `perseus bench` (25-keyframe window) for no better depth.
  int prior_fusion_neighbours = 3;
  bool prior_fusion_in_frontend = false;
  // The fusion also gives a cell of the valid image without a prior of its own (a sensor's
  // dropout, a model's invalid pixels) the mean of what two or more neighbours' priors say there.
  bool prior_fusion_fills_holes = true;
  // RGB-D: what the prior is; a measured one runs with `measured_prior`'s settings in place of
  // photometric_in_frontend, correspondence.dark_level and prior_scale_freedom.
  DepthPriorKind prior_kind = DepthPriorKind::kModel;
  MeasuredPriorOptions measured_prior;

  bool threaded = false;
  size_t queue_capacity = 8;

  static DenseBAOptions BackendBADefaults() {
    DenseBAOptions o;
    o.lambda = 1e-5;
    o.pose_diagonal = 1e-2;
    return o;
  }
  bool Check() const;
  // These options with prior_kind's settings in place (what Slam runs with).
  SlamOptions ForPriorKind() const;
};

// Slam::RefineWithPositions: the global BA once more, with every keyframe's camera position held
// near a known one (a robot's measurement carried into the SLAM frame): the flow keeps the shape of
// the trajectory and the depths, the positions keep its scale along the way.
struct KnownPosition {
  int64_t t_ns = 0;  // a keyframe's timestamp
  Vec3 position;     // of the camera in the SLAM frame, output units (KeyframeResult's)
  double sigma = 0;  // standard deviation per axis, output units
};
struct PositionRefinementOptions {
  // A position's weight in BA is information_scale / σ² (σ in SLAM units). A flow residual of
  // σ ≈ 0.5 grid px at confidence 1 weighs confidence_scale (1e-3) per px², 2.5e-4 / σ², but the
  // flow's thousands of residuals per edge are far from independent: on `perseus bench` (bph-sub,
  // bph-2, RGB-D, σ of the smoothed robot positions ≈ 0.05 mm) 2.5e-4 left the scale drift as it
  // was (−7.1 / +10.5%), 3e-3 / 3e-2 / 0.3 / 1 gave trajectory ATE 0.286 / 0.132 / 0.126 / 0.128
  // mm on bph-sub (0.545 without) and drift ranges −1.6 / +8.1 … −0.5 / +3.4%.
  double information_scale = 1.0;
  // A BA on the global BA's last correspondences, then this many rounds of correspondence
  // refinement + BA.
  int rounds = 1;
  // RGB-D: SlamOptions::prior_scale_freedom during the refinement (the positions give the scale
  // along the way, the depth priors their shape).
  double prior_scale_freedom = 1.0;
  bool Check() const {
    return information_scale > 0 && rounds >= 0 && prior_scale_freedom >= 0 &&
           prior_scale_freedom <= 1;
  }
};

enum class TrackingStatus { kOk, kLost };

struct SlamFrame {
  cv::Mat image;     // CV_8UC3 (or CV_8UC1) SLAM input
  cv::Mat depth_mm;  // optional CV_32F depth prior, same size; 0 or NaN = missing
  cv::Mat valid;     // optional CV_8U valid-pixel mask, same size
  int64_t t_ns = 0;
  // Optional source of depth_mm when it is empty: called at most once, and only if the frame
  // becomes a keyframe (only keyframes carry a prior), so an expensive depth model need not run
  // on the frames the motion filter skips. May return an empty Mat (no prior for this frame).
  // In threaded mode it runs on the SLAM worker thread; its time counts in the frame's time_ms.
  std::function<cv::Mat()> depth_source;
};

struct FrameResult {
  int64_t t_ns = 0;
  TrackingStatus status = TrackingStatus::kOk;
  bool keyframe = false;
  double time_ms = 0;  // processing time of this frame in the frontend
  double flow_px = 0;  // motion filter's mean flow from the last keyframe (grid px)
  double confident_fraction = 0;
  const char* reason = "";  // why a frame was lost
};

struct KeyframeResult {
  int64_t t_ns = 0;
  int frame_index = 0;
  int segment = 0;     // map segment (restarts after tracking loss)
  SE3 world_from_cam;  // translation in output units (see SlamResult::unit)
  cv::Mat inv_depth;   // CV_32F grid, 1 / output unit
  cv::Mat image;       // the SLAM input image
  cv::Mat valid;       // CV_8U valid-pixel mask of the input (empty: all valid)
  // CV_32F grid (empty where the priors were not fused): per cell, the share of the neighbouring
  // keyframes' priors that agree within 2% with the fused prior (SlamOptions::
  // prior_fusion_neighbours; a cell filled from them, prior_fusion_fills_holes: of those that
  // filled it), 0 where none sees the cell or it has no prior, own or filled. Fused
  // priors make neighbouring keyframes' depths agree with one another; this says whether the priors
  // themselves did.
  cv::Mat prior_support;
};

struct SlamTiming {
  double frontend_s = 0;  // all Track() work
  double global_ba_s = 0;
  double filler_s = 0;
  double refine_s = 0;  // RefineWithPositions (its BA and the trajectory filled again)
  int frames = 0;
};

class Slam {
 public:
  Slam(const PinholeCamera& camera, const SlamOptions& options);
  ~Slam();
  Slam(const Slam&) = delete;
  Slam& operator=(const Slam&) = delete;

  // Processes (or, in threaded mode, queues) one frame. Timestamps must increase.
  void Track(SlamFrame frame);
  // Steps of the work after the stream (each round's correspondences, each BA, the trajectory
  // filler): called with the steps done and the steps in all, once before the first step and
  // after each.
  using StepProgress = std::function<void(int done, int total)>;
  // Drains the queue, runs the global BA and fills every frame's pose. Call once.
  void Finish(const StepProgress& progress = {});
  // After Finish(): refines the keyframes with known camera positions (keyframes without one keep
  // only the flow and priors) and fills every frame's pose again. May be called more than once.
  void RefineWithPositions(const std::vector<KnownPosition>& positions,
                           const PositionRefinementOptions& options = {},
                           const StepProgress& progress = {});

  // After Finish(): every tracked frame's pose world_from_cam (lost frames interpolated where they
  // lie between keyframes of one segment, omitted otherwise).
  Trajectory trajectory() const;
  std::vector<KeyframeResult> keyframes() const;
  const std::vector<FrameResult>& frame_results() const;
  const SlamTiming& timing() const;
  // Millimetres per SLAM unit (1 when no depth prior was given).
  double scale_mm() const;
  bool metric() const;
  int num_restarts() const;
  const GridCamera& grid() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace perseus::slam

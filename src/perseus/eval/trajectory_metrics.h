// Trajectory accuracy against ground truth (TUM trajectories of world_from_cam).
//
// Association: every estimated pose is paired with the ground-truth pose at the same time,
// either interpolated between the neighbouring ground-truth samples (SE3, slerp; default) or
// the nearest ground-truth sample within `max_time_difference_ns`. Estimated poses outside the
// ground truth's time span are dropped; no pair at all is an InputError naming both time spans.
//
// ATE: positions aligned by Umeyama (Sim3 for monocular SLAM, whose scale is arbitrary; SE3 for
// an already metric trajectory), then the RMSE of |gt − T est| (gt units, mm).
// RPE: over pairs of associated poses `rpe_delta` apart, the error of the relative motion
// E = (gt_i⁻¹ gt_j)⁻¹ (est_i⁻¹ est_j) with est translations scaled by the alignment scale:
// RMSE of its translation (mm) and of its rotation angle (degrees).
// Scale: the alignment scale s (gt ≈ s R est + t; 1 for a perfectly metric trajectory) and the
// ratio of path lengths est/gt over the associated poses.
#pragma once

#include <cstdint>
#include <vector>

#include "perseus/geometry/sim3.h"
#include "perseus/geometry/trajectory.h"

namespace perseus::eval {

enum class TimeAssociation { kInterpolate, kNearest };

struct TrajectoryMetricsOptions {
  TimeAssociation association = TimeAssociation::kInterpolate;
  // For kNearest: the largest time difference of a pair (20 ms: half a frame at 25 fps).
  int64_t max_time_difference_ns = 20'000'000;
  // Estimate the scale in the alignment (Sim3) or not (SE3).
  bool with_scale = true;
  // RPE between associated poses this many pairs apart.
  int rpe_delta = 1;
  bool Check() const;
};

struct TrajectoryMetrics {
  int num_estimated = 0;
  int num_pairs = 0;
  double overlap_s = 0;  // time span of the associated pairs
  Sim3 gt_from_est;
  double ate_rmse = 0, ate_mean = 0, ate_median = 0, ate_max = 0;  // gt units
  double rpe_trans_rmse = 0;                                       // gt units
  double rpe_rot_rmse_deg = 0;
  double alignment_scale = 1;    // s of gt_from_est
  double path_length_ratio = 0;  // length(est) / length(gt) over the pairs
  bool with_scale = true;
};

struct PosePair {
  int64_t t_ns;
  SE3 est, gt;
};

// Pairs estimated and ground-truth poses by time. Throws InputError when either is empty or they
// do not overlap in time.
std::vector<PosePair> AssociateByTime(const Trajectory& estimated, const Trajectory& ground_truth,
                                      const TrajectoryMetricsOptions& options);

// Throws InputError (naming the time spans) when fewer than 3 pairs associate.
TrajectoryMetrics ComputeTrajectoryMetrics(const Trajectory& estimated,
                                           const Trajectory& ground_truth,
                                           const TrajectoryMetricsOptions& options = {});

}  // namespace perseus::eval

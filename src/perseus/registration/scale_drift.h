// Scale drift against the robot (DESIGN §8): one similarity base_from_slam cannot place a map
// whose scale wanders along the trajectory (monocular SLAM, or a depth prior whose scale differs
// between parts of the anatomy), so after the global alignment the robot-held camera positions
// also give a slowly varying scale.
//
// Model: the robot camera positions q_i (base frame, mm) at the SLAM poses' times are the SLAM
// positions after the global similarity, u_i, with every step between consecutive poses scaled
// by a smooth factor σ(t):
//
//     q_i ≈ p_i,   p_i − p_{i−1} = σ(t_{i−½}) (u_i − u_{i−1}),
//
// σ piecewise linear between knots spread evenly from the first pose to the last, as close to
// `knot_spacing_s` apart as fits, neighbouring knots within about
// `max_change_per_knot` of each other (a smoothness prior) and all near 1 (a weak prior). The
// corrected positions p and the knots are one sparse linear least-squares problem; robot samples
// far from the model (beyond max(3 noise, outlier_sigmas × the robust spread)) are trimmed. Each
// SLAM pose then has its own similarity: X ↦ p_i + σ_i (S·X − u_i), S the global one, which
// carries that pose's keyframe depth with it. With σ ≡ 1 this is S itself.
//
// The robot's kinematic noise (≈ 0.2–0.3 mm per sample at the tip) bounds what can be seen: a
// few percent of scale over a few millimetres of travel, which is why the knots are seconds apart.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "perseus/geometry/sim3.h"
#include "perseus/geometry/trajectory.h"
#include "perseus/registration/trajectory_alignment.h"

namespace perseus::registration {

struct ScaleDriftOptions {
  bool enabled = true;
  double knot_spacing_s = 4.0;
  // Smoothness: the expected change of σ from one knot to the next (standard deviation).
  double max_change_per_knot = 0.02;
  // Weak prior σ ≈ 1 (standard deviation), so that knots without motion stay put.
  double prior_sigma = 0.2;
  // Robot camera position noise per axis (mm), and how closely consecutive SLAM steps are kept
  // (mm per step): their ratio, not their size, shapes the fit.
  double robot_noise_mm = 0.25;
  double step_noise_mm = 0.001;
  double outlier_sigmas = 3.0;
  int trim_iterations = 4;
  bool Check() const;
};

struct ScaleDrift {
  // Per SLAM pose (the trajectory's order): its time and its similarity base_from_slam.
  std::vector<int64_t> t_ns;
  std::vector<Sim3> base_from_slam;
  std::vector<int64_t> knot_t_ns;
  std::vector<double> knot_scale;           // σ at each knot (relative to the global scale)
  double min_scale = 1.0, max_scale = 1.0;  // of σ over the poses
  double rmse_before_mm = 0.0;  // robot against the global alignment (the same inlier pairs)
  double rmse_after_mm = 0.0;   // robot against the corrected positions
  int num_pairs = 0, num_inliers = 0;

  // The similarity of the pose nearest to t_ns (a keyframe is a pose of the trajectory it was
  // fitted on, so normally the exact one).
  const Sim3& At(int64_t t_ns) const;
};

// Fits σ(t) for `slam` (world_from_cam, SLAM frame) against the robot camera
// base_from_ee(t + alignment.time_offset_ns) · ee_from_cam, starting from the global
// `alignment`. Poses outside the robot log's span follow the model without a robot term. Throws
// InputError when fewer than 3 poses overlap the robot log.
ScaleDrift FitScaleDrift(const Trajectory& slam, const Trajectory& base_from_ee,
                         const SE3& ee_from_cam, const TrajectoryAlignment& alignment,
                         const ScaleDriftOptions& options = {});

// scale_drift.csv: t_s, sigma (relative to the global scale), scale_mm_per_unit — one row per
// knot, written atomically.
void WriteScaleDriftCsv(const std::string& path, const ScaleDrift& drift,
                        const TrajectoryAlignment& alignment);

}  // namespace perseus::registration

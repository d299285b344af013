// Iterative closest point with scale: places a reconstruction (any scale, e.g. SLAM units or a
// roughly registered map) onto a reference surface (a CT point cloud, mm), starting from a rough
// initial similarity — as the method does after its manual initialisation.
//
// Two stages, both minimising over a similarity target_from_source = (s, R, t):
//   1. point-to-point with scale: closest-point correspondences, each step solved in closed form
//      by Umeyama's method (geometry/umeyama.h) on the inlier pairs;
//   2. point-to-plane: Gauss–Newton on sum_i (n_i · (T p_i − q_i))², 7 parameters (6 without
//      scale), left perturbation T ← Exp(δ) T with δ = (ρ, φ, σ) as in geometry/sim3.h; the
//      target normals are the cloud's own or estimated by PCA of their neighbours.
// Pairs farther apart than the correspondence distance (target units) are rejected in both.
#pragma once

#include "perseus/geometry/sim3.h"
#include "perseus/io/point_cloud_io.h"

namespace perseus {

struct IcpOptions {
  // Point-to-point (with scale) iterations; 0 skips the stage.
  int point_to_point_iterations = 60;
  // Point-to-plane iterations after it; 0 skips the stage.
  int point_to_plane_iterations = 30;
  // Estimate the scale (7 DoF) or only a rigid motion (6 DoF, scale kept from `initial`).
  bool with_scale = true;
  // Correspondences farther than this (target units, mm for a CT) are rejected. It must cover
  // the error of the initial alignment: a few mm for a manual initialisation inside an airway.
  double max_correspondence_distance = 5.0;
  // The distance shrinks geometrically to this value over the point-to-point stage, so a rough
  // start converges while the final fit is not biased by outliers (≤ max; 0 = keep max).
  double final_correspondence_distance = 0.0;
  // A stage stops when an update changes the transform by less than this (relative).
  double convergence_tolerance = 1e-7;
  // Use at most this many source points (an even stride over the cloud; deterministic).
  size_t max_source_points = 200000;
  // Neighbours for normal estimation when the target cloud has no normals.
  int normal_neighbors = 12;
  // The scale may move at most this factor away from the initial one (either way). Scaled ICP on
  // a partial reconstruction can otherwise shrink it onto a small patch of the surface.
  double max_scale_change = 1.5;
  // Minimum share of source points with a correspondence for the result to be usable.
  double min_fitness = 0.3;
  bool Check() const;
};

struct IcpResult {
  Sim3 target_from_source;
  double rmse = 0.0;     // RMS closest-point distance of the inliers after alignment (target units)
  double fitness = 0.0;  // share of used source points with a correspondence
  int num_inliers = 0;
  int iterations = 0;  // over both stages
  bool converged = false;
  // False when too few correspondences remained (fitness < min_fitness): the alignment diverged
  // or the initial alignment was too far off.
  bool IsUsable() const { return usable; }
  bool usable = false;
  bool scale_at_limit = false;  // the scale was clamped by max_scale_change
};

// Aligns `source` onto `target` (target ≈ T * source). Throws InputError when either cloud is
// empty or the options are invalid; an alignment that fails returns usable = false.
IcpResult AlignIcp(const PointCloud& source, const PointCloud& target, const Sim3& initial,
                   const IcpOptions& options = {});

}  // namespace perseus

// Reconstruction accuracy against a ground-truth surface (DESIGN §9), both clouds in the CT
// frame, mm.
//
// Distance to the CT surface: the CT is a dense point cloud, so the distance of a reconstructed
// point is the Euclidean distance to its nearest CT point (point-to-point, k-d tree). This is
// what the method reports; it over-estimates the distance to the true surface by at most about
// half the CT point spacing (a 0.25 mm mesh: < 0.13 mm, much less for points near a CT point).
// With `point_to_plane` and CT normals, the distance to the tangent plane of the nearest CT point
// is used instead (never larger than the point-to-point distance).
//
//   median     median closest-point distance, reconstruction → CT
//   chamfer    one-sided Chamfer distance: the mean of those distances
//   hausdorff  one-sided Hausdorff distance: their maximum
//   coverage   share of CT points with a reconstructed point within `coverage_threshold_mm`
#pragma once

#include <string>
#include <vector>

#include "perseus/io/point_cloud_io.h"

namespace perseus::eval {

struct SurfaceMetricsOptions {
  // A CT point counts as covered when a reconstructed point lies within this distance (mm).
  double coverage_threshold_mm = 1.0;
  // Distance to the nearest CT point's tangent plane instead of to the point (needs CT normals;
  // ignored with a warning otherwise).
  bool point_to_plane = false;
  // Warn when the bounding boxes of the two clouds differ in size by more than this factor
  // (clouds in different units, e.g. m against mm, differ by 1000).
  double scale_warning_factor = 5.0;
  bool Check() const;
};

struct SurfaceMetrics {
  size_t num_points = 0;     // reconstructed points
  size_t num_ct_points = 0;  // reference points
  double median_mm = 0;
  double chamfer_mm = 0;    // mean
  double hausdorff_mm = 0;  // max
  double rmse_mm = 0;
  double p90_mm = 0;    // 90th percentile, for a robust "worst"
  double coverage = 0;  // 0..1
  double coverage_threshold_mm = 0;
  bool point_to_plane = false;
  // Human-readable warnings (units look wrong, no overlap, ...); also logged.
  std::vector<std::string> warnings;
};

// Computes the metrics of `reconstruction` against `ct`. Throws InputError naming `what` (e.g.
// "map" or "target") when a cloud is empty. `distances`, when given, receives the closest-point
// distance of every reconstructed point (mm), for heat-map colouring; `ct_covered`, per CT
// point, 1 where it counts as covered.
SurfaceMetrics ComputeSurfaceMetrics(const PointCloud& reconstruction, const PointCloud& ct,
                                     const SurfaceMetricsOptions& options = {},
                                     std::vector<float>* distances = nullptr,
                                     const std::string& what = "reconstruction",
                                     std::vector<uint8_t>* ct_covered = nullptr);

// A warning when the bounding-box diagonals of `a` and `b` differ by more than `factor`
// (likely different units, or a placement with the wrong scale); empty when they agree.
std::string CheckScalesAgree(const PointCloud& a, const std::string& a_name, const PointCloud& b,
                             const std::string& b_name, double factor);

}  // namespace perseus::eval

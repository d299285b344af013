#include "perseus/eval/surface_metrics.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <Eigen/Geometry>

#include "perseus/registration/point_index.h"
#include "perseus/util/check.h"
#include "perseus/util/logging.h"

namespace perseus::eval {

bool SurfaceMetricsOptions::Check() const {
  return coverage_threshold_mm > 0 && scale_warning_factor > 1;
}

namespace {

double BoxDiagonal(const PointCloud& c) {
  Eigen::AlignedBox3f box;
  for (const auto& p : c.points) box.extend(p);
  return c.empty() ? 0.0 : static_cast<double>(box.diagonal().norm());
}

}  // namespace

std::string CheckScalesAgree(const PointCloud& a, const std::string& a_name, const PointCloud& b,
                             const std::string& b_name, double factor) {
  const double da = BoxDiagonal(a), db = BoxDiagonal(b);
  if (da <= 0 || db <= 0) return {};
  const double ratio = da / db;
  if (ratio <= factor && ratio >= 1.0 / factor) return {};
  return fmt::format(
      "the scale looks wrong: the {} spans {:.4g} (bounding-box diagonal) but the {} spans {:.4g}, "
      "{:.3g} times {}; are they in different units (mm vs m) or is the placement's scale wrong?",
      a_name, da, b_name, db, ratio > 1 ? ratio : 1 / ratio, ratio > 1 ? "larger" : "smaller");
}

SurfaceMetrics ComputeSurfaceMetrics(const PointCloud& reconstruction, const PointCloud& ct,
                                     const SurfaceMetricsOptions& options,
                                     std::vector<float>* distances, const std::string& what,
                                     std::vector<uint8_t>* ct_covered) {
  PERSEUS_CHECK(options.Check(), "surface metrics: invalid options");
  PERSEUS_CHECK(!reconstruction.empty(), "{}: the cloud is empty (no points to evaluate)", what);
  PERSEUS_CHECK(!ct.empty(), "{}: the CT reference cloud is empty", what);

  SurfaceMetrics m;
  m.num_points = reconstruction.size();
  m.num_ct_points = ct.size();
  m.coverage_threshold_mm = options.coverage_threshold_mm;
  const std::string scale_warning =
      CheckScalesAgree(reconstruction, what, ct, "CT reference", options.scale_warning_factor);
  if (!scale_warning.empty()) m.warnings.push_back(what + ": " + scale_warning);

  bool use_plane = options.point_to_plane;
  if (use_plane && ct.normals.size() != ct.size()) {
    m.warnings.push_back(what +
                         ": point-to-plane distances need CT normals; the CT cloud has none, "
                         "using point-to-point");
    use_plane = false;
  }
  m.point_to_plane = use_plane;

  // Both k-d trees at once (the builds are sequential inside nanoflann).
  std::unique_ptr<PointIndex> ct_tree, rec_tree;
  tbb::parallel_invoke([&] { ct_tree = std::make_unique<PointIndex>(ct.points); },
                       [&] { rec_tree = std::make_unique<PointIndex>(reconstruction.points); });
  const PointIndex& ct_index = *ct_tree;
  const PointIndex& rec_index = *rec_tree;

  // Reconstruction → CT.
  std::vector<float> d(reconstruction.size());
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, d.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) {
          uint32_t j = 0;
          float d2 = 0;
          ct_index.Nearest(reconstruction.points[i], &j, &d2);
          const Eigen::Vector3d diff = (reconstruction.points[i] - ct.points[j]).cast<double>();
          double dist = diff.norm();
          if (use_plane) {
            const Eigen::Vector3d n = ct.normals[j].cast<double>();
            if (n.squaredNorm() > 0.5) dist = std::abs(n.normalized().dot(diff));
          }
          d[i] = static_cast<float>(dist);
        }
      });

  // Sums in double and in a fixed order, so the result does not depend on threading.
  double sum = 0, sum_sq = 0, max = 0;
  for (float x : d) {
    sum += x;
    sum_sq += static_cast<double>(x) * x;
    max = std::max<double>(max, x);
  }
  m.chamfer_mm = sum / d.size();
  m.rmse_mm = std::sqrt(sum_sq / d.size());
  m.hausdorff_mm = max;
  std::vector<float> sorted = d;
  auto quantile = [&](double q) {
    // Linear interpolation between order statistics (the usual median for even counts).
    const double pos = q * (sorted.size() - 1);
    const size_t lo = static_cast<size_t>(std::floor(pos));
    const size_t hi = std::min(lo + 1, sorted.size() - 1);
    std::nth_element(sorted.begin(), sorted.begin() + lo, sorted.end());
    const double a = sorted[lo];
    const double b = hi == lo ? a : *std::min_element(sorted.begin() + lo + 1, sorted.end());
    return a + (pos - lo) * (b - a);
  };
  m.median_mm = quantile(0.5);
  m.p90_mm = quantile(0.9);

  // Coverage: CT → reconstruction, a ball query that stops at the first point found.
  const float radius = static_cast<float>(options.coverage_threshold_mm);
  const std::vector<uint32_t> ct_order = SpatialOrder(ct.points);
  std::vector<uint8_t> covered_flags(ct.size(), 0);
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, ct.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t k = r.begin(); k != r.end(); ++k)
          covered_flags[ct_order[k]] = rec_index.AnyWithin(ct.points[ct_order[k]], radius);
      });
  const size_t covered = std::count(covered_flags.begin(), covered_flags.end(), uint8_t{1});
  m.coverage = static_cast<double>(covered) / ct.size();

  if (m.coverage == 0.0) {
    m.warnings.push_back(fmt::format(
        "{}: no CT point has a reconstructed point within {} mm: the clouds do not overlap "
        "(wrong placement or frame?)",
        what, options.coverage_threshold_mm));
  }
  for (const auto& w : m.warnings) PERSEUS_LOG_WARN("{}", w);
  if (distances) *distances = std::move(d);
  if (ct_covered) *ct_covered = std::move(covered_flags);
  return m;
}

}  // namespace perseus::eval

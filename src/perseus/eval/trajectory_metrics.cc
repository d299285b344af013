#include "perseus/eval/trajectory_metrics.h"

#include <algorithm>
#include <cmath>

#include "perseus/geometry/umeyama.h"
#include "perseus/util/check.h"

namespace perseus::eval {

bool TrajectoryMetricsOptions::Check() const {
  return max_time_difference_ns >= 0 && rpe_delta >= 1;
}

namespace {

std::string Span(const Trajectory& t) {
  return fmt::format("[{:.3f}, {:.3f}] s ({} poses)", t.start_ns() * 1e-9, t.end_ns() * 1e-9,
                     t.size());
}

}  // namespace

std::vector<PosePair> AssociateByTime(const Trajectory& est, const Trajectory& gt,
                                      const TrajectoryMetricsOptions& options) {
  PERSEUS_CHECK(options.Check(), "trajectory metrics: invalid options");
  PERSEUS_CHECK(!est.empty(), "estimated trajectory: no poses");
  PERSEUS_CHECK(!gt.empty(), "ground-truth trajectory: no poses");
  std::vector<PosePair> pairs;
  const auto& g = gt.poses();
  for (const StampedPose& e : est.poses()) {
    if (options.association == TimeAssociation::kInterpolate) {
      if (auto p = gt.At(e.t_ns)) pairs.push_back({e.t_ns, e.pose, *p});
      continue;
    }
    auto it = std::lower_bound(g.begin(), g.end(), e.t_ns,
                               [](const StampedPose& s, int64_t t) { return s.t_ns < t; });
    const StampedPose* best = nullptr;
    if (it != g.end()) best = &*it;
    if (it != g.begin()) {
      const StampedPose* prev = &*(it - 1);
      if (!best || e.t_ns - prev->t_ns < best->t_ns - e.t_ns) best = prev;
    }
    if (best && std::llabs(best->t_ns - e.t_ns) <= options.max_time_difference_ns) {
      pairs.push_back({e.t_ns, e.pose, best->pose});
    }
  }
  PERSEUS_CHECK(!pairs.empty(),
                "trajectories do not overlap in time: the estimate spans {} and the ground truth "
                "{}{} (same clock? timestamps in seconds?)",
                Span(est), Span(gt),
                options.association == TimeAssociation::kNearest
                    ? fmt::format(", no pair within {} ms", options.max_time_difference_ns * 1e-6)
                    : "");
  return pairs;
}

TrajectoryMetrics ComputeTrajectoryMetrics(const Trajectory& est, const Trajectory& gt,
                                           const TrajectoryMetricsOptions& options) {
  const std::vector<PosePair> pairs = AssociateByTime(est, gt, options);
  PERSEUS_CHECK(pairs.size() >= 3,
                "trajectories overlap in only {} pose(s) (need 3 to align): the estimate spans {} "
                "and the ground truth {}",
                pairs.size(), Span(est), Span(gt));
  TrajectoryMetrics m;
  m.num_estimated = static_cast<int>(est.size());
  m.num_pairs = static_cast<int>(pairs.size());
  m.overlap_s = (pairs.back().t_ns - pairs.front().t_ns) * 1e-9;
  m.with_scale = options.with_scale;

  std::vector<Vec3> src, dst;
  for (const PosePair& p : pairs) {
    src.push_back(p.est.translation());
    dst.push_back(p.gt.translation());
  }
  const AlignmentResult align = AlignUmeyama(src, dst, options.with_scale);
  m.gt_from_est = align.dst_from_src;
  m.alignment_scale = m.gt_from_est.scale();

  std::vector<double> err(pairs.size());
  double sum = 0, sum_sq = 0;
  for (size_t i = 0; i < pairs.size(); ++i) {
    err[i] = (dst[i] - m.gt_from_est * src[i]).norm();
    sum += err[i];
    sum_sq += err[i] * err[i];
    m.ate_max = std::max(m.ate_max, err[i]);
  }
  m.ate_mean = sum / err.size();
  m.ate_rmse = std::sqrt(sum_sq / err.size());
  std::vector<double> sorted = err;
  std::sort(sorted.begin(), sorted.end());
  const size_t n = sorted.size();
  m.ate_median = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);

  // RPE with the estimate in the ground truth's scale.
  const double s = m.alignment_scale;
  double t_sq = 0, r_sq = 0;
  int count = 0;
  double len_est = 0, len_gt = 0;
  for (size_t i = 0; i + 1 < pairs.size(); ++i) {
    len_est += (src[i + 1] - src[i]).norm();
    len_gt += (dst[i + 1] - dst[i]).norm();
  }
  for (size_t i = 0; i + options.rpe_delta < pairs.size(); ++i) {
    const size_t j = i + options.rpe_delta;
    SE3 d_est = pairs[i].est.Inverse() * pairs[j].est;
    d_est.translation() *= s;
    const SE3 d_gt = pairs[i].gt.Inverse() * pairs[j].gt;
    const SE3 e = d_gt.Inverse() * d_est;
    t_sq += e.translation().squaredNorm();
    const double a = e.RotationAngle() * 180.0 / M_PI;
    r_sq += a * a;
    ++count;
  }
  if (count > 0) {
    m.rpe_trans_rmse = std::sqrt(t_sq / count);
    m.rpe_rot_rmse_deg = std::sqrt(r_sq / count);
  }
  m.path_length_ratio = len_gt > 0 ? len_est / len_gt : 0.0;
  return m;
}

}  // namespace perseus::eval

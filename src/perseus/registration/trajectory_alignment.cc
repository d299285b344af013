#include "perseus/registration/trajectory_alignment.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "perseus/io/transform_io.h"
#include "perseus/util/check.h"
#include "perseus/util/statistics.h"

namespace perseus::registration {

bool TrajectoryAlignmentOptions::Check() const {
  return orientation_weight >= 0 && min_inlier_threshold_mm > 0 && outlier_sigmas > 0 &&
         trim_iterations >= 0 && max_time_offset_ns >= 0 && time_offset_step_ns > 0;
}

namespace {

// Similarity from the pairs flagged in `use`.
Sim3 FitSimilarity(const std::vector<SE3>& src, const std::vector<SE3>& dst,
                   const std::vector<bool>& use, const TrajectoryAlignmentOptions& options) {
  Vec3 mean_s = Vec3::Zero(), mean_d = Vec3::Zero();
  int n = 0;
  for (size_t i = 0; i < src.size(); ++i) {
    if (!use[i]) continue;
    mean_s += src[i].translation();
    mean_d += dst[i].translation();
    ++n;
  }
  mean_s /= n;
  mean_d /= n;
  double var_s = 0, var_d = 0;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();  // Σ (d − d̄)(s − s̄)ᵀ
  Eigen::Matrix3d rot = Eigen::Matrix3d::Zero();  // Σ R_d R_sᵀ
  for (size_t i = 0; i < src.size(); ++i) {
    if (!use[i]) continue;
    const Vec3 ds = src[i].translation() - mean_s, dd = dst[i].translation() - mean_d;
    var_s += ds.squaredNorm();
    var_d += dd.squaredNorm();
    cov += dd * ds.transpose();
    rot += dst[i].rotation_matrix() * src[i].rotation_matrix().transpose();
  }
  // Both terms made scale-free so the weight means the same at any SLAM scale.
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  if (var_s > 0 && var_d > 0) M += cov / std::sqrt(var_s * var_d);
  M += options.orientation_weight * rot / n;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
  const Eigen::Matrix3d R = svd.matrixU() * D * svd.matrixV().transpose();
  double scale = 1.0;
  if (options.with_scale) {
    PERSEUS_CHECK(var_s > 1e-18,
                  "trajectory alignment: the SLAM keyframes do not move, so the "
                  "scale cannot be estimated");
    double num = 0;
    for (size_t i = 0; i < src.size(); ++i) {
      if (!use[i]) continue;
      num += (dst[i].translation() - mean_d).dot(R * (src[i].translation() - mean_s));
    }
    scale = num / var_s;
    PERSEUS_CHECK(scale > 0,
                  "trajectory alignment: the best-fitting scale is not positive "
                  "({}): the trajectories do not correspond",
                  scale);
  }
  return Sim3(scale, R, mean_d - scale * R * mean_s);
}

}  // namespace

TrajectoryAlignment AlignPoses(const std::vector<SE3>& src, const std::vector<SE3>& dst,
                               const TrajectoryAlignmentOptions& options) {
  PERSEUS_REQUIRE(options.Check());
  PERSEUS_CHECK_EQ(src.size(), dst.size(), "trajectory alignment: pose counts");
  PERSEUS_CHECK_GE(src.size(), 3u, "trajectory alignment: synchronised pose pairs");
  const size_t n = src.size();
  std::vector<bool> use(n, true);
  Sim3 S;
  std::vector<double> residual(n);
  for (int it = 0; it <= options.trim_iterations; ++it) {
    S = FitSimilarity(src, dst, use, options);
    for (size_t i = 0; i < n; ++i) {
      residual[i] = (dst[i].translation() - S * src[i].translation()).norm();
    }
    std::vector<double> used;
    for (size_t i = 0; i < n; ++i) {
      if (use[i]) used.push_back(residual[i]);
    }
    const double threshold =
        std::max(options.min_inlier_threshold_mm, options.outlier_sigmas * 1.4826 * Median(used));
    std::vector<bool> next(n);
    size_t count = 0;
    for (size_t i = 0; i < n; ++i) {
      next[i] = residual[i] <= threshold;
      count += next[i];
    }
    if (count < 3 || next == use) break;
    use = next;
  }
  TrajectoryAlignment out;
  out.base_from_slam = S;
  out.num_pairs = static_cast<int>(n);
  out.inliers = use;
  double sum_p = 0, sum_r = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!use[i]) continue;
    ++out.num_inliers;
    sum_p += residual[i] * residual[i];
    const Eigen::Quaterniond d = (S.rotation() * src[i].rotation()).conjugate() * dst[i].rotation();
    sum_r += std::pow(SE3(d, Vec3::Zero()).RotationAngle() * 180.0 / M_PI, 2);
  }
  out.position_rmse_mm = std::sqrt(sum_p / out.num_inliers);
  out.rotation_rmse_deg = std::sqrt(sum_r / out.num_inliers);
  return out;
}

namespace {

TrajectoryAlignment AlignAtOffset(const Trajectory& slam, const Trajectory& base_from_ee,
                                  const SE3& ee_from_cam, int64_t offset_ns,
                                  const TrajectoryAlignmentOptions& options) {
  std::vector<SE3> src, dst;
  std::vector<int64_t> times;
  for (const StampedPose& p : slam.poses()) {
    const auto robot = base_from_ee.At(p.t_ns + offset_ns);
    if (!robot) continue;
    src.push_back(p.pose);
    dst.push_back(*robot * ee_from_cam);
    times.push_back(p.t_ns);
  }
  PERSEUS_CHECK(src.size() >= 3,
                "registration: only {} SLAM poses fall inside the robot log's time span: SLAM "
                "[{:.3f}, {:.3f}] s, robot [{:.3f}, {:.3f}] s (robot_t = slam_t + {:.3f} s); the "
                "robot log does not overlap the video",
                src.size(), slam.empty() ? 0.0 : slam.start_ns() * 1e-9,
                slam.empty() ? 0.0 : slam.end_ns() * 1e-9, base_from_ee.start_ns() * 1e-9,
                base_from_ee.end_ns() * 1e-9, offset_ns * 1e-9);
  TrajectoryAlignment a = AlignPoses(src, dst, options);
  a.time_offset_ns = offset_ns;
  a.pair_t_ns = std::move(times);
  return a;
}

// Lower is better: the position RMSE over the inliers, with outliers charged at the threshold so
// an offset cannot win by declaring everything an outlier.
double Cost(const TrajectoryAlignment& a) {
  const double outliers = a.num_pairs - a.num_inliers;
  return (a.position_rmse_mm * a.position_rmse_mm * a.num_inliers + outliers * 1e2) / a.num_pairs;
}

}  // namespace

TrajectoryAlignment AlignTrajectoryToRobot(const Trajectory& slam, const Trajectory& base_from_ee,
                                           const SE3& ee_from_cam,
                                           const TrajectoryAlignmentOptions& options) {
  PERSEUS_REQUIRE(options.Check());
  PERSEUS_CHECK(!slam.empty(), "registration: the SLAM trajectory is empty");
  PERSEUS_CHECK(!base_from_ee.empty(), "registration: the robot log is empty");
  if (!options.estimate_time_offset) {
    return AlignAtOffset(slam, base_from_ee, ee_from_cam, 0, options);
  }
  // Coarse grid, then a finer grid around the best.
  auto search = [&](int64_t centre, int64_t half_width, int64_t step) {
    TrajectoryAlignment best;
    double best_cost = std::numeric_limits<double>::infinity();
    for (int64_t off = centre - half_width; off <= centre + half_width; off += step) {
      try {
        TrajectoryAlignment a = AlignAtOffset(slam, base_from_ee, ee_from_cam, off, options);
        const double c = Cost(a);
        if (c < best_cost) {
          best_cost = c;
          best = std::move(a);
        }
      } catch (const InputError&) {
        // Too little overlap at this offset.
      }
    }
    PERSEUS_CHECK(std::isfinite(best_cost),
                  "registration: the robot log [{:.3f}, {:.3f}] s does not overlap the video "
                  "[{:.3f}, {:.3f}] s by 3 keyframes for any clock offset within ±{:.3f} s",
                  base_from_ee.start_ns() * 1e-9, base_from_ee.end_ns() * 1e-9,
                  slam.start_ns() * 1e-9, slam.end_ns() * 1e-9, options.max_time_offset_ns * 1e-9);
    return best;
  };
  const TrajectoryAlignment coarse =
      search(0, options.max_time_offset_ns, options.time_offset_step_ns);
  const int64_t fine_step = std::max<int64_t>(1, options.time_offset_step_ns / 10);
  return search(coarse.time_offset_ns, options.time_offset_step_ns, fine_step);
}

std::optional<Vec3> SmoothedRobotCameraPosition(const Trajectory& base_from_ee,
                                                const SE3& ee_from_cam, int64_t t_ns,
                                                int64_t time_offset_ns, int64_t half_window_ns,
                                                int* samples) {
  PERSEUS_REQUIRE(half_window_ns >= 0);
  if (samples != nullptr) *samples = 0;
  const int64_t t = t_ns + time_offset_ns;
  if (base_from_ee.empty() || t < base_from_ee.start_ns() || t > base_from_ee.end_ns())
    return std::nullopt;
  const std::vector<StampedPose>& log = base_from_ee.poses();
  auto it = std::lower_bound(log.begin(), log.end(), t - half_window_ns,
                             [](const StampedPose& p, int64_t v) { return p.t_ns < v; });
  // Normal equations of p(τ) = a + b τ, τ = (t_k − t) in seconds.
  double s0 = 0, s1 = 0, s2 = 0;
  Vec3 m0 = Vec3::Zero(), m1 = Vec3::Zero();
  int n = 0;
  for (; it != log.end() && it->t_ns <= t + half_window_ns; ++it) {
    const double tau = static_cast<double>(it->t_ns - t) * 1e-9;
    const Vec3 q = (it->pose * ee_from_cam).translation();
    s0 += 1;
    s1 += tau;
    s2 += tau * tau;
    m0 += q;
    m1 += tau * q;
    ++n;
  }
  const double det = s0 * s2 - s1 * s1;
  if (n < 2 || det <= 1e-12 * std::max(1.0, s0 * s2)) return std::nullopt;
  if (samples != nullptr) *samples = n;
  return (s2 * m0 - s1 * m1) / det;  // a, the line at τ = 0
}

void WriteRegistrationYaml(const std::string& path, const TrajectoryAlignment& a) {
  WriteTransformYaml(path, "base_from_slam", a.base_from_slam.Matrix(),
                     {{"scale", a.base_from_slam.scale()},
                      {"position_rmse_mm", a.position_rmse_mm},
                      {"rotation_rmse_deg", a.rotation_rmse_deg},
                      {"inliers", a.num_inliers},
                      {"pairs", a.num_pairs},
                      {"time_offset_s", a.time_offset_ns * 1e-9}});
}

}  // namespace perseus::registration

#include "perseus/registration/scale_drift.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/statistics.h"

namespace perseus::registration {
namespace {
// The share of the robot samples (overlapping the trajectory) a scale drift must explain.
constexpr double kMinInlierShare = 0.8;
}  // namespace

bool ScaleDriftOptions::Check() const {
  return knot_spacing_s > 0 && max_change_per_knot > 0 && prior_sigma > 0 && robot_noise_mm > 0 &&
         step_noise_mm > 0 && outlier_sigmas > 0 && trim_iterations >= 0;
}

const Sim3& ScaleDrift::At(int64_t t) const {
  PERSEUS_REQUIRE(!t_ns.empty(), "the scale drift has no poses");
  const auto it = std::lower_bound(t_ns.begin(), t_ns.end(), t);
  size_t i = static_cast<size_t>(it - t_ns.begin());
  if (i == t_ns.size() || (i > 0 && t - t_ns[i - 1] < *it - t)) --i;
  return base_from_slam[i];
}

namespace {

// σ(t) = w0 σ_k + w1 σ_{k+1}: the hat-function weights of the two knots around t.
struct KnotWeights {
  int k = 0;
  double w0 = 1, w1 = 0;
};

KnotWeights WeightsAt(int64_t t, int64_t t0, double spacing_ns, int num_knots) {
  const double f = static_cast<double>(t - t0) / spacing_ns;
  KnotWeights w;
  w.k = std::clamp(static_cast<int>(std::floor(f)), 0, num_knots - 2);
  const double a = std::clamp(f - w.k, 0.0, 1.0);
  w.w0 = 1 - a;
  w.w1 = a;
  return w;
}

}  // namespace

ScaleDrift FitScaleDrift(const Trajectory& slam, const Trajectory& base_from_ee,
                         const SE3& ee_from_cam, const TrajectoryAlignment& alignment,
                         const ScaleDriftOptions& options) {
  PERSEUS_REQUIRE(options.Check());
  PERSEUS_CHECK(slam.size() >= 3, "registration: scale drift needs 3 SLAM poses, got {}",
                slam.size());
  const std::vector<StampedPose>& poses = slam.poses();
  const int n = static_cast<int>(poses.size());
  const Sim3& S = alignment.base_from_slam;

  // Globally aligned SLAM positions u and robot camera positions q.
  std::vector<Vec3> u(n);
  std::vector<std::optional<Vec3>> q(n);
  int overlap = 0;
  for (int i = 0; i < n; ++i) {
    u[i] = S * poses[i].pose.translation();
    if (const auto robot = base_from_ee.At(poses[i].t_ns + alignment.time_offset_ns)) {
      q[i] = (*robot * ee_from_cam).translation();
      ++overlap;
    }
  }
  PERSEUS_CHECK(overlap >= 3,
                "registration: only {} SLAM poses fall inside the robot log's time span for the "
                "scale drift",
                overlap);

  // Knots from the first pose to the last, as close to knot_spacing_s apart as fits.
  const int64_t t0 = poses.front().t_ns;
  const double span_ns = static_cast<double>(std::max<int64_t>(1, poses.back().t_ns - t0));
  const int num_knots =
      std::max(2, static_cast<int>(std::lround(span_ns / (options.knot_spacing_s * 1e9))) + 1);
  const double spacing_ns = span_ns / (num_knots - 1);
  std::vector<KnotWeights> step_w(n), pose_w(n);
  for (int i = 0; i < n; ++i) {
    pose_w[i] = WeightsAt(poses[i].t_ns, t0, spacing_ns, num_knots);
    if (i > 0)
      step_w[i] = WeightsAt((poses[i].t_ns + poses[i - 1].t_ns) / 2, t0, spacing_ns, num_knots);
  }

  // Unknowns: p_0..p_{n-1} (3 each), then the knots.
  const int num_unknowns = 3 * n + num_knots;
  const int sigma0 = 3 * n;
  std::vector<bool> inlier(n);
  for (int i = 0; i < n; ++i) inlier[i] = q[i].has_value();
  Eigen::VectorXd x;
  const double wr = 1.0 / options.robot_noise_mm, ws = 1.0 / options.step_noise_mm;
  const double wd = 1.0 / options.max_change_per_knot, wp = 1.0 / options.prior_sigma;
  for (int iteration = 0; iteration <= options.trim_iterations; ++iteration) {
    std::vector<Eigen::Triplet<double>> J;
    std::vector<double> b;
    int row = 0;
    for (int i = 0; i < n; ++i) {
      if (inlier[i]) {
        for (int a = 0; a < 3; ++a) {
          J.emplace_back(row, 3 * i + a, wr);
          b.push_back(wr * (*q[i])[a]);
          ++row;
        }
      }
      if (i == 0) continue;
      const Vec3 du = u[i] - u[i - 1];
      const KnotWeights& w = step_w[i];
      for (int a = 0; a < 3; ++a) {
        J.emplace_back(row, 3 * i + a, ws);
        J.emplace_back(row, 3 * (i - 1) + a, -ws);
        J.emplace_back(row, sigma0 + w.k, -ws * w.w0 * du[a]);
        J.emplace_back(row, sigma0 + w.k + 1, -ws * w.w1 * du[a]);
        b.push_back(0.0);
        ++row;
      }
    }
    for (int k = 0; k < num_knots; ++k) {
      J.emplace_back(row, sigma0 + k, wp);
      b.push_back(wp);
      ++row;
      if (k + 1 < num_knots) {
        J.emplace_back(row, sigma0 + k + 1, wd);
        J.emplace_back(row, sigma0 + k, -wd);
        b.push_back(0.0);
        ++row;
      }
    }
    Eigen::SparseMatrix<double> Js(row, num_unknowns);
    Js.setFromTriplets(J.begin(), J.end());
    const Eigen::Map<const Eigen::VectorXd> bv(b.data(), row);
    const Eigen::SparseMatrix<double> H = Js.transpose() * Js;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(H);
    PERSEUS_CHECK(solver.info() == Eigen::Success,
                  "registration: the scale drift system is singular ({} poses, {} knots)", n,
                  num_knots);
    x = solver.solve(Js.transpose() * bv);

    // Trim robot samples far from the model (kinematic glitches, a clock jump).
    std::vector<double> residual(n, 0.0), residuals;
    for (int i = 0; i < n; ++i) {
      if (!q[i]) continue;
      residual[i] = (x.segment<3>(3 * i) - *q[i]).norm();
      residuals.push_back(residual[i]);
    }
    const double threshold = std::max(3.0 * std::sqrt(3.0) * options.robot_noise_mm,
                                      options.outlier_sigmas * 1.4826 * Median(residuals));
    std::vector<bool> next(n);
    for (int i = 0; i < n; ++i) next[i] = q[i] && residual[i] <= threshold;
    if (next == inlier) break;
    inlier = std::move(next);
  }

  ScaleDrift drift;
  drift.num_pairs = overlap;
  double before = 0, after = 0;
  for (int i = 0; i < n; ++i) {
    if (!inlier[i]) continue;
    ++drift.num_inliers;
    before += (u[i] - *q[i]).squaredNorm();
    after += (x.segment<3>(3 * i) - *q[i]).squaredNorm();
  }
  PERSEUS_CHECK(drift.num_inliers >= 3,
                "registration: only {} robot samples agree with the scale drift model",
                drift.num_inliers);
  // A drifting scale explains every robot sample but a few glitches; where it leaves many
  // far off, or needs a factor at or below zero, SLAM's trajectory does not follow the robot's
  // (tracking went wrong) and a smooth factor would only bend the map.
  const double min_knot = *std::min_element(x.data() + sigma0, x.data() + sigma0 + num_knots);
  PERSEUS_CHECK(drift.num_inliers >= kMinInlierShare * overlap && min_knot > 0,
                "registration: SLAM's trajectory does not follow the robot's: a smooth scale "
                "factor fits {} of {} robot samples (at least {:.0f}% needed), its smallest "
                "value {:.3f}",
                drift.num_inliers, overlap, 100 * kMinInlierShare, min_knot);
  drift.rmse_before_mm = std::sqrt(before / drift.num_inliers);
  drift.rmse_after_mm = std::sqrt(after / drift.num_inliers);
  for (int k = 0; k < num_knots; ++k) {
    drift.knot_t_ns.push_back(t0 + static_cast<int64_t>(std::llround(k * spacing_ns)));
    drift.knot_scale.push_back(x[sigma0 + k]);
  }
  drift.min_scale = std::numeric_limits<double>::infinity();
  drift.max_scale = -std::numeric_limits<double>::infinity();
  drift.t_ns.reserve(n);
  drift.base_from_slam.reserve(n);
  for (int i = 0; i < n; ++i) {
    const KnotWeights& w = pose_w[i];
    const double sigma = w.w0 * x[sigma0 + w.k] + w.w1 * x[sigma0 + w.k + 1];
    drift.min_scale = std::min(drift.min_scale, sigma);
    drift.max_scale = std::max(drift.max_scale, sigma);
    const Vec3 p = x.segment<3>(3 * i);
    drift.t_ns.push_back(poses[i].t_ns);
    drift.base_from_slam.push_back(Sim3(sigma, Eigen::Quaterniond::Identity(), p - sigma * u[i]) *
                                   S);
  }
  return drift;
}

void WriteScaleDriftCsv(const std::string& path, const ScaleDrift& drift,
                        const TrajectoryAlignment& alignment) {
  std::string text = "t_s,sigma,scale_mm_per_unit\n";
  for (size_t k = 0; k < drift.knot_t_ns.size(); ++k) {
    text += fmt::format("{:.3f},{:.5f},{:.6g}\n", drift.knot_t_ns[k] * 1e-9, drift.knot_scale[k],
                        drift.knot_scale[k] * alignment.base_from_slam.scale());
  }
  WriteTextFileAtomically(path, text);
}

}  // namespace perseus::registration

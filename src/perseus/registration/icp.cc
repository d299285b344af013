#include "perseus/registration/icp.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <Eigen/Cholesky>

#include "perseus/geometry/umeyama.h"
#include "perseus/registration/point_index.h"
#include "perseus/util/check.h"
#include "perseus/util/logging.h"

namespace perseus {

bool IcpOptions::Check() const {
  return point_to_point_iterations >= 0 && point_to_plane_iterations >= 0 &&
         point_to_point_iterations + point_to_plane_iterations > 0 &&
         max_correspondence_distance > 0 && final_correspondence_distance >= 0 &&
         final_correspondence_distance <= max_correspondence_distance &&
         convergence_tolerance >= 0 && max_source_points >= 3 && normal_neighbors >= 3 &&
         min_fitness >= 0 && min_fitness <= 1 && max_scale_change >= 1;
}

namespace {

// Closest target point of every source point under T (or -1 beyond max_dist).
void FindCorrespondences(const std::vector<Vec3>& src, const Sim3& T, const PointIndex& index,
                         double max_dist, std::vector<int64_t>* match) {
  match->assign(src.size(), -1);
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, src.size(), 2048), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) {
          uint32_t j;
          float d2;
          if (index.Nearest((T * src[i]).cast<float>(), &j, &d2, static_cast<float>(max_dist))) {
            (*match)[i] = j;
          }
        }
      });
}

// Size of a change of similarity, translations relative to `extent`.
double ChangeNorm(const Sim3& a, const Sim3& b, double extent) {
  Vec7 d = (b * a.Inverse()).Log();
  d.head<3>() /= extent;
  return d.norm();
}

}  // namespace

IcpResult AlignIcp(const PointCloud& source, const PointCloud& target, const Sim3& initial,
                   const IcpOptions& options) {
  PERSEUS_CHECK(options.Check(), "ICP: invalid options");
  PERSEUS_CHECK(!source.empty(), "ICP: the source cloud is empty");
  PERSEUS_CHECK(!target.empty(), "ICP: the target cloud is empty");

  // An even stride over the source keeps the subsample deterministic and spread out.
  std::vector<Vec3> src;
  const size_t stride = (source.size() + options.max_source_points - 1) / options.max_source_points;
  for (size_t i = 0; i < source.size(); i += std::max<size_t>(stride, 1)) {
    src.push_back(source.points[i].cast<double>());
  }
  const PointIndex index(target.points);
  Eigen::AlignedBox3f box;
  for (const auto& p : target.points) box.extend(p);
  const double extent = std::max(1e-9, static_cast<double>(box.diagonal().norm()));

  IcpResult result;
  Sim3 T = initial;
  std::vector<int64_t> match;
  const double d_max = options.max_correspondence_distance;
  const double d_end =
      options.final_correspondence_distance > 0 ? options.final_correspondence_distance : d_max;

  const double s_min = initial.scale() / options.max_scale_change;
  const double s_max = initial.scale() * options.max_scale_change;

  // Stage 1: point-to-point with scale (Umeyama on the current pairs).
  const int n1 = options.point_to_point_iterations;
  for (int it = 0; it < n1; ++it) {
    const double frac = n1 > 1 ? static_cast<double>(it) / (n1 - 1) : 1.0;
    const double d = d_max * std::pow(d_end / d_max, frac);
    FindCorrespondences(src, T, index, d, &match);
    std::vector<Vec3> a, b;
    for (size_t i = 0; i < src.size(); ++i) {
      if (match[i] < 0) continue;
      a.push_back(options.with_scale ? src[i] : initial.scale() * src[i]);
      b.push_back(target.points[match[i]].cast<double>());
    }
    ++result.iterations;
    if (a.size() < 3) break;
    Sim3 next = AlignUmeyama(a, b, options.with_scale).dst_from_src;
    if (options.with_scale && (next.scale() > s_max || next.scale() < s_min)) {
      // Re-solve rigidly at the clamped scale.
      const double s = std::clamp(next.scale(), s_min, s_max);
      for (auto& p : a) p *= s;
      next = AlignUmeyama(a, b, false).dst_from_src * Sim3(s, Mat3::Identity(), Vec3::Zero());
      result.scale_at_limit = true;
    }
    if (!options.with_scale) next = next * Sim3(initial.scale(), Mat3::Identity(), Vec3::Zero());
    const double change = ChangeNorm(T, next, extent);
    T = next;
    const bool at_final_distance = d_end == d_max || it == n1 - 1;
    if (change < options.convergence_tolerance && at_final_distance) {
      result.converged = true;
      break;
    }
  }

  // Stage 2: point-to-plane, Gauss–Newton with a small Levenberg damping for flat regions where
  // the scale or an in-plane motion is not observable.
  if (options.point_to_plane_iterations > 0) {
    std::vector<Eigen::Vector3f> normals = target.normals;
    if (normals.size() != target.size()) normals = EstimateNormals(index, options.normal_neighbors);
    const int dof = options.with_scale ? 7 : 6;
    result.converged = false;
    double best_cost = -1;
    Sim3 best_T = T;
    for (int it = 0; it < options.point_to_plane_iterations; ++it) {
      FindCorrespondences(src, T, index, d_end, &match);
      Mat7 H = Mat7::Zero();
      Vec7 g = Vec7::Zero();
      double cost = 0;
      int n = 0;
      for (size_t i = 0; i < src.size(); ++i) {
        if (match[i] < 0) continue;
        const Eigen::Vector3d nrm = normals[match[i]].cast<double>();
        if (nrm.squaredNorm() < 0.5) continue;
        const Vec3 x = T * src[i];
        const double r = nrm.dot(x - target.points[match[i]].cast<double>());
        Vec7 J;
        J << nrm, x.cross(nrm), nrm.dot(x);
        H += J * J.transpose();
        g += J * r;
        cost += r * r;
        ++n;
      }
      ++result.iterations;
      if (n < dof) break;
      // Converged when the cost stops decreasing (relative 1e-9): once the correspondences flip
      // back and forth between two sets, the steps stay above the tolerance without improving.
      // Keep the best transform seen.
      if (best_cost >= 0 && cost >= best_cost * (1 - 1e-9)) {
        T = best_T;
        result.converged = true;
        break;
      }
      best_cost = cost;
      best_T = T;
      const Eigen::MatrixXd Hd = H.topLeftCorner(dof, dof);
      Eigen::MatrixXd A = Hd;
      A.diagonal() += 1e-9 * Hd.diagonal().cwiseMax(1e-12);
      const Eigen::VectorXd step = A.ldlt().solve(-g.head(dof));
      if (!step.allFinite()) break;
      Vec7 delta = Vec7::Zero();
      delta.head(dof) = step;
      Sim3 next = Sim3::Exp(delta) * T;
      if (next.scale() > s_max || next.scale() < s_min) {
        next = Sim3(std::clamp(next.scale(), s_min, s_max), next.rotation(), next.translation());
        result.scale_at_limit = true;
      }
      const double change = ChangeNorm(T, next, extent);
      T = next;
      if (change < options.convergence_tolerance) {
        result.converged = true;
        break;
      }
    }
  }

  // Final statistics at the final correspondence distance.
  FindCorrespondences(src, T, index, d_end, &match);
  double sum_sq = 0;
  for (size_t i = 0; i < src.size(); ++i) {
    if (match[i] < 0) continue;
    sum_sq += (T * src[i] - target.points[match[i]].cast<double>()).squaredNorm();
    ++result.num_inliers;
  }
  result.target_from_source = T;
  result.fitness = static_cast<double>(result.num_inliers) / src.size();
  result.rmse = result.num_inliers > 0 ? std::sqrt(sum_sq / result.num_inliers) : 0.0;
  result.usable = result.fitness >= options.min_fitness && result.num_inliers >= 3;
  if (result.scale_at_limit) {
    PERSEUS_LOG_WARN("ICP: the scale reached the limit of {}x the initial scale (max_scale_change)",
                     options.max_scale_change);
  }
  if (!result.usable) {
    PERSEUS_LOG_WARN(
        "ICP: only {:.1f}% of the points have a correspondence within {} (need {:.0f}%): the "
        "initial alignment is probably too far off",
        100 * result.fitness, d_end, 100 * options.min_fitness);
  }
  return result;
}

}  // namespace perseus

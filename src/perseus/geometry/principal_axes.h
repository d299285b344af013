// The principal axes of a point set (the directions of its largest spreads), for pictures that
// look at a cloud or a path from the side that shows most of it (mapping's map pictures and
// viewer, eval's heat map, registration's path picture).
#pragma once

#include <algorithm>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

namespace perseus {

// The mean of the points and their principal axes (columns, largest spread first; a
// right-handed frame), from a subsample of at most 100 000 points. Identity for an empty set.
// `Point` is any Eigen 3-vector (float or double).
template <typename Point>
Eigen::Matrix3d PrincipalAxes(const std::vector<Point>& points, Eigen::Vector3d* mean) {
  *mean = Eigen::Vector3d::Zero();
  if (points.empty()) return Eigen::Matrix3d::Identity();
  const size_t stride = std::max<size_t>(1, points.size() / 100000);
  size_t n = 0;
  for (size_t i = 0; i < points.size(); i += stride, ++n)
    *mean += points[i].template cast<double>();
  *mean /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < points.size(); i += stride) {
    const Eigen::Vector3d d = points[i].template cast<double>() - *mean;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);  // eigenvalues ascending
  Eigen::Matrix3d axes;
  axes.col(0) = es.eigenvectors().col(2);
  axes.col(1) = es.eigenvectors().col(1);
  axes.col(2) = axes.col(0).cross(axes.col(1));
  return axes;
}

}  // namespace perseus

// Central-difference Jacobians, the reference every analytic Jacobian is tested against
// (GTSAM's practice). f maps an N-vector to an M-vector; `plus` applies a perturbation
// (defaults to vector addition, pass a retraction for manifold variables).
#pragma once

#include <functional>

#include <Eigen/Core>

namespace perseus {

template <int M, int N>
Eigen::Matrix<double, M, N> NumericalJacobian(
    const std::function<Eigen::Matrix<double, M, 1>(const Eigen::Matrix<double, N, 1>&)>& f,
    const Eigen::Matrix<double, N, 1>& x, double h = 1e-6) {
  Eigen::Matrix<double, M, N> J;
  for (int i = 0; i < N; ++i) {
    Eigen::Matrix<double, N, 1> dx = Eigen::Matrix<double, N, 1>::Zero();
    dx[i] = h;
    J.col(i) = (f(x + dx) - f(x - dx)) / (2.0 * h);
  }
  return J;
}

}  // namespace perseus

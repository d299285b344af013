#include "perseus/geometry/sim3.h"

#include <cmath>

#include <Eigen/LU>

#include "perseus/geometry/so3.h"
#include "perseus/util/check.h"

namespace perseus {

Sim3::Sim3(double scale, const Eigen::Quaterniond& q, const Vec3& t)
    : scale_(scale), q_(q.normalized()), t_(t) {
  PERSEUS_REQUIRE(scale > 0.0 && std::isfinite(scale), "scale = {}", scale);
}

Mat3 Sim3TranslationJacobian(const Vec3& phi, double sigma) {
  // W = C I + A hat(phi) + B hat(phi)^2, with
  //   C = ∫ e^{σu} du, A = ∫ e^{σu} sin(θu)/θ du, B = ∫ e^{σu} (1 - cos(θu))/θ² du.
  const double theta = phi.norm();
  const double t2 = theta * theta;
  const Mat3 K = so3::Hat(phi);
  const double es = std::exp(sigma);
  double A, B, C;
  if (std::abs(sigma) < 1e-6) {
    C = 1.0 + sigma / 2.0;
    if (theta < 1e-5) {
      A = 0.5 + sigma / 3.0;
      B = 1.0 / 6.0 + sigma / 8.0;
    } else {
      A = (1.0 - std::cos(theta)) / t2;
      B = (theta - std::sin(theta)) / (t2 * theta);
      // First-order correction in sigma of both integrals.
      A += sigma * (std::sin(theta) - theta * std::cos(theta)) / (t2 * theta);
      B += sigma * (t2 / 2.0 - theta * std::sin(theta) - std::cos(theta) + 1.0) / (t2 * t2);
    }
  } else {
    C = (es - 1.0) / sigma;
    if (theta < 1e-5) {
      A = (es * (sigma - 1.0) + 1.0) / (sigma * sigma);
      B = (es * (sigma * sigma - 2.0 * sigma + 2.0) - 2.0) / (2.0 * sigma * sigma * sigma);
    } else {
      const double s = std::sin(theta), c = std::cos(theta);
      const double d = sigma * sigma + t2;
      const double P = (es * (sigma * s - theta * c) + theta) / d;  // ∫ e^{σu} sin(θu)
      const double Q = (es * (sigma * c + theta * s) - sigma) / d;  // ∫ e^{σu} cos(θu)
      A = P / theta;
      B = (C - Q) / t2;
    }
  }
  return C * Mat3::Identity() + A * K + B * K * K;
}

Sim3 Sim3::Exp(const Vec7& xi) {
  const Vec3 rho = xi.head<3>();
  const Vec3 phi = xi.segment<3>(3);
  const double sigma = xi[6];
  return Sim3(std::exp(sigma), so3::Exp(phi), Sim3TranslationJacobian(phi, sigma) * rho);
}

Vec7 Sim3::Log() const {
  const Vec3 phi = so3::Log(q_);
  const double sigma = std::log(scale_);
  Vec7 xi;
  xi.head<3>() = Sim3TranslationJacobian(phi, sigma).lu().solve(t_);
  xi.segment<3>(3) = phi;
  xi[6] = sigma;
  return xi;
}

Sim3 Sim3::Inverse() const {
  const Eigen::Quaterniond qi = q_.conjugate();
  const double si = 1.0 / scale_;
  return Sim3(si, qi, -si * (qi * t_));
}

SE3 Sim3::TransformPose(const SE3& world_from_cam) const {
  return SE3(q_ * world_from_cam.rotation(), *this * world_from_cam.translation());
}

Mat37 Sim3::ActionJacobianSim(const Vec3& p) const {
  const Vec3 sp = *this * p;
  Mat37 J;
  J.leftCols<3>().setIdentity();
  J.block<3, 3>(0, 3) = -so3::Hat(sp);
  J.col(6) = sp;
  return J;
}

Mat4 Sim3::Matrix() const {
  Mat4 m = Mat4::Identity();
  m.topLeftCorner<3, 3>() = scale_ * rotation_matrix();
  m.topRightCorner<3, 1>() = t_;
  return m;
}

}  // namespace perseus

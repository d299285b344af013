#include "perseus/geometry/so3.h"

#include <cmath>

namespace perseus::so3 {

Mat3 Hat(const Vec3& v) {
  Mat3 m;
  m << 0, -v.z(), v.y(),  //
      v.z(), 0, -v.x(),   //
      -v.y(), v.x(), 0;
  return m;
}

Vec3 Vee(const Mat3& m) { return Vec3(m(2, 1), m(0, 2), m(1, 0)); }

Eigen::Quaterniond Exp(const Vec3& phi) {
  const double theta = phi.norm();
  if (theta < 1e-8) {
    // Second-order series keeps exp/log consistent near the identity.
    Eigen::Quaterniond q(1.0, 0.5 * phi.x(), 0.5 * phi.y(), 0.5 * phi.z());
    return q.normalized();
  }
  const double half = 0.5 * theta;
  const double k = std::sin(half) / theta;
  return Eigen::Quaterniond(std::cos(half), k * phi.x(), k * phi.y(), k * phi.z());
}

Vec3 Log(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // shortest rotation, theta in [0, pi]
  const Vec3 v = q.vec();
  const double s = v.norm();
  if (s < 1e-8) {
    // theta ≈ 2 s, and phi ≈ 2 v / w.
    return 2.0 * v / q.w();
  }
  const double theta = 2.0 * std::atan2(s, q.w());
  return theta / s * v;
}

Mat3 LeftJacobian(const Vec3& phi) {
  const double theta = phi.norm();
  const Mat3 K = Hat(phi);
  if (theta < 1e-5) return Mat3::Identity() + 0.5 * K + K * K / 6.0;
  const double t2 = theta * theta;
  return Mat3::Identity() + (1.0 - std::cos(theta)) / t2 * K +
         (theta - std::sin(theta)) / (t2 * theta) * K * K;
}

Mat3 LeftJacobianInverse(const Vec3& phi) {
  const double theta = phi.norm();
  const Mat3 K = Hat(phi);
  if (theta < 1e-5) return Mat3::Identity() - 0.5 * K + K * K / 12.0;
  const double t2 = theta * theta;
  const double c = 1.0 / t2 - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Mat3::Identity() - 0.5 * K + c * K * K;
}

}  // namespace perseus::so3

#include "perseus/geometry/se3.h"

#include <algorithm>
#include <cmath>

#include "perseus/geometry/so3.h"

namespace perseus {

SE3 SE3::FromMatrix(const Mat4& m) {
  // Nearest rotation through the SVD, so slightly non-orthogonal input is accepted.
  Eigen::JacobiSVD<Mat3> svd(m.topLeftCorner<3, 3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) {
    Mat3 U = svd.matrixU();
    U.col(2) *= -1;
    R = U * svd.matrixV().transpose();
  }
  return SE3(R, m.topRightCorner<3, 1>());
}

SE3 SE3::Exp(const Vec6& xi) {
  const Vec3 rho = xi.head<3>();
  const Vec3 phi = xi.tail<3>();
  return SE3(so3::Exp(phi), so3::LeftJacobian(phi) * rho);
}

Vec6 SE3::Log() const {
  const Vec3 phi = so3::Log(q_);
  Vec6 xi;
  xi.head<3>() = so3::LeftJacobianInverse(phi) * t_;
  xi.tail<3>() = phi;
  return xi;
}

Mat6 SE3::Adjoint() const {
  const Mat3 R = rotation_matrix();
  Mat6 ad = Mat6::Zero();
  ad.topLeftCorner<3, 3>() = R;
  ad.topRightCorner<3, 3>() = so3::Hat(t_) * R;
  ad.bottomRightCorner<3, 3>() = R;
  return ad;
}

Mat36 SE3::ActionJacobianPose(const Vec3& p) const {
  Mat36 J;
  J.leftCols<3>().setIdentity();
  J.rightCols<3>() = -so3::Hat(*this * p);
  return J;
}

Mat4 SE3::Matrix() const {
  Mat4 m = Mat4::Identity();
  m.topLeftCorner<3, 3>() = rotation_matrix();
  m.topRightCorner<3, 1>() = t_;
  return m;
}

double SE3::RotationAngle() const { return so3::Log(q_).norm(); }

SE3 Interpolate(const SE3& a, const SE3& b, double s) {
  return SE3(a.rotation().slerp(s, b.rotation()),
             (1.0 - s) * a.translation() + s * b.translation());
}

Eigen::Matrix<double, 7, 1> ToTum(const SE3& pose) {
  Eigen::Matrix<double, 7, 1> v;
  const auto& q = pose.rotation();
  v << pose.translation(), q.x(), q.y(), q.z(), q.w();
  return v;
}

SE3 FromTum(const Eigen::Matrix<double, 7, 1>& v) {
  return SE3(Eigen::Quaterniond(v[6], v[3], v[4], v[5]), v.head<3>());
}

}  // namespace perseus

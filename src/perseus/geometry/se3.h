// Rigid transforms, named by their frames: `world_from_cam * p_in_cam = p_in_world`,
// `a_from_b * b_from_c = a_from_c` (DESIGN §3). Translation units are the caller's (mm outside
// SLAM).
//
// Tangent vectors are ordered (rho, phi): translation part first, rotation vector second, with
// Exp(rho, phi) = [Exp(phi), Jl(phi) rho; 0, 1]. Perturbations are on the left:
// T' = Exp(delta) * T.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace perseus {

using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat36 = Eigen::Matrix<double, 3, 6>;

class SE3 {
 public:
  SE3() : q_(Eigen::Quaterniond::Identity()), t_(Vec3::Zero()) {}
  SE3(const Eigen::Quaterniond& q, const Vec3& t) : q_(q.normalized()), t_(t) {}
  SE3(const Mat3& R, const Vec3& t) : q_(Eigen::Quaterniond(R).normalized()), t_(t) {}

  static SE3 Identity() { return SE3(); }
  // From a 4×4 homogeneous matrix; the rotation block is projected onto SO(3).
  static SE3 FromMatrix(const Mat4& m);
  static SE3 Exp(const Vec6& xi);
  Vec6 Log() const;

  SE3 Inverse() const {
    const Eigen::Quaterniond qi = q_.conjugate();
    return SE3(qi, -(qi * t_));
  }
  SE3 operator*(const SE3& other) const { return SE3(q_ * other.q_, q_ * other.t_ + t_); }
  Vec3 operator*(const Vec3& p) const { return q_ * p + t_; }

  // Adjoint: Exp(Ad * xi) = T Exp(xi) T^-1.
  Mat6 Adjoint() const;

  // d(T p)/d(delta) for T' = Exp(delta) T, at delta = 0: [I, -hat(T p)].
  Mat36 ActionJacobianPose(const Vec3& p) const;
  // d(T p)/dp = R.
  Mat3 ActionJacobianPoint() const { return rotation_matrix(); }

  const Eigen::Quaterniond& rotation() const { return q_; }
  Mat3 rotation_matrix() const { return q_.toRotationMatrix(); }
  const Vec3& translation() const { return t_; }
  Vec3& translation() { return t_; }
  void set_rotation(const Eigen::Quaterniond& q) { q_ = q.normalized(); }
  Mat4 Matrix() const;

  // Angle of the rotation, radians in [0, pi].
  double RotationAngle() const;

 private:
  Eigen::Quaterniond q_;
  Vec3 t_;
};

// Pose between a (s = 0) and b (s = 1): slerp of the rotation, linear translation. This is the
// interpolation of a rigidly held camera between two timestamps (DESIGN §8).
SE3 Interpolate(const SE3& a, const SE3& b, double s);

// TUM order: tx ty tz qx qy qz qw.
Eigen::Matrix<double, 7, 1> ToTum(const SE3& pose);
SE3 FromTum(const Eigen::Matrix<double, 7, 1>& v);

}  // namespace perseus

// Similarity transforms x -> s R x + t, e.g. `ct_from_slam` or `base_from_slam`: they carry the
// arbitrary scale of monocular SLAM into millimetres (DESIGN §3, §8).
//
// Tangent vectors are ordered (rho, phi, sigma) with s = exp(sigma); perturbations on the left.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "perseus/geometry/se3.h"

namespace perseus {

using Vec7 = Eigen::Matrix<double, 7, 1>;
using Mat7 = Eigen::Matrix<double, 7, 7>;
using Mat37 = Eigen::Matrix<double, 3, 7>;

class Sim3 {
 public:
  Sim3() : scale_(1.0), q_(Eigen::Quaterniond::Identity()), t_(Vec3::Zero()) {}
  Sim3(double scale, const Eigen::Quaterniond& q, const Vec3& t);
  Sim3(double scale, const Mat3& R, const Vec3& t) : Sim3(scale, Eigen::Quaterniond(R), t) {}
  explicit Sim3(const SE3& pose) : Sim3(1.0, pose.rotation(), pose.translation()) {}

  static Sim3 Identity() { return Sim3(); }
  static Sim3 Exp(const Vec7& xi);
  Vec7 Log() const;

  Sim3 Inverse() const;
  Sim3 operator*(const Sim3& o) const {
    return Sim3(scale_ * o.scale_, q_ * o.q_, scale_ * (q_ * o.t_) + t_);
  }
  Vec3 operator*(const Vec3& p) const { return scale_ * (q_ * p) + t_; }

  // Applies the similarity to a camera pose world_from_cam: the result is a rigid pose whose
  // translation is mapped (scaled) and whose rotation is rotated; the scale does not enter the
  // rotation. (new_world_from_cam = [R Rc, s R tc + t].)
  SE3 TransformPose(const SE3& world_from_cam) const;

  // d(S p)/d(delta) for S' = Exp(delta) S at delta = 0: [I, -hat(S p), S p].
  Mat37 ActionJacobianSim(const Vec3& p) const;

  double scale() const { return scale_; }
  const Eigen::Quaterniond& rotation() const { return q_; }
  Mat3 rotation_matrix() const { return q_.toRotationMatrix(); }
  const Vec3& translation() const { return t_; }
  Mat4 Matrix() const;
  SE3 RigidPart() const { return SE3(q_, t_); }

 private:
  double scale_;
  Eigen::Quaterniond q_;
  Vec3 t_;
};

// The matrix W(phi, sigma) = ∫0^1 exp(sigma u) Exp(phi u) du with t = W rho in Sim3::Exp.
Mat3 Sim3TranslationJacobian(const Vec3& phi, double sigma);

}  // namespace perseus

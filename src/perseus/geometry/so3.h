// SO(3) helpers on Eigen: hat, exp/log, and the left/right Jacobians of exp.
//
// Conventions: rotation vectors phi in radians; Exp(phi) = exp(hat(phi)).
// The left Jacobian Jl(phi) satisfies Exp(phi + d) ≈ Exp(Jl(phi) d) Exp(phi), the right Jacobian
// Jr(phi) = Jl(-phi) satisfies Exp(phi + d) ≈ Exp(phi) Exp(Jr(phi) d).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace perseus::so3 {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

// The skew-symmetric matrix with Hat(a) * b = a × b.
Mat3 Hat(const Vec3& v);
Vec3 Vee(const Mat3& m);

Eigen::Quaterniond Exp(const Vec3& phi);
// Rotation vector of q, with |phi| in [0, pi].
Vec3 Log(const Eigen::Quaterniond& q);

Mat3 LeftJacobian(const Vec3& phi);
Mat3 LeftJacobianInverse(const Vec3& phi);
inline Mat3 RightJacobian(const Vec3& phi) { return LeftJacobian(-phi); }
inline Mat3 RightJacobianInverse(const Vec3& phi) { return LeftJacobianInverse(-phi); }

}  // namespace perseus::so3

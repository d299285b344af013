#include "perseus/geometry/so3.h"

#include <functional>

#include <gtest/gtest.h>

#include "perseus/geometry/numerical_derivative.h"
#include "perseus/util/testing.h"

namespace perseus::so3 {
namespace {

TEST(SO3, HatIsCrossProduct) {
  const Vec3 a(1, 2, 3), b(-2, 0.5, 4);
  EXPECT_TRUE((Hat(a) * b).isApprox(a.cross(b)));
  EXPECT_TRUE(Vee(Hat(a)).isApprox(a));
}

TEST(SO3, ExpLogRoundTrip) {
  Rng rng = perseus::testing::TestRng();
  for (int i = 0; i < 200; ++i) {
    Vec3 phi = rng.NormalVector<3>(1.0);
    if (phi.norm() > 3.0) phi *= 3.0 / phi.norm();
    if (i < 10) phi *= 1e-9 * (i + 1);  // near the identity
    EXPECT_LT((Log(Exp(phi)) - phi).norm(), 1e-9) << phi.transpose();
  }
}

TEST(SO3, ExpMatchesAngleAxis) {
  const Vec3 phi(0.3, -0.2, 1.1);
  const Eigen::AngleAxisd aa(phi.norm(), phi.normalized());
  EXPECT_TRUE(Exp(phi).toRotationMatrix().isApprox(aa.toRotationMatrix(), 1e-12));
}

TEST(SO3, LeftJacobianMatchesNumericalDerivative) {
  Rng rng = perseus::testing::TestRng();
  for (int i = 0; i < 20; ++i) {
    const Vec3 phi = rng.NormalVector<3>(0.8) * (i == 0 ? 1e-7 : 1.0);
    const Eigen::Quaterniond R = Exp(phi);
    // Exp(phi + d) = Exp(Jl d) Exp(phi)  =>  Jl = d Log(Exp(phi + d) Exp(phi)^-1) / d d.
    std::function<Vec3(const Vec3&)> f = [&](const Vec3& d) {
      return Log(Exp(phi + d) * R.conjugate());
    };
    const Mat3 numeric = perseus::NumericalJacobian<3, 3>(f, Vec3::Zero());
    EXPECT_LT((LeftJacobian(phi) - numeric).norm(), 1e-6) << "phi " << phi.transpose();
    std::function<Vec3(const Vec3&)> g = [&](const Vec3& d) {
      return Log(R.conjugate() * Exp(phi + d));
    };
    EXPECT_LT((RightJacobian(phi) - perseus::NumericalJacobian<3, 3>(g, Vec3::Zero())).norm(),
              1e-6);
  }
}

TEST(SO3, JacobianInverses) {
  Rng rng = perseus::testing::TestRng();
  for (int i = 0; i < 20; ++i) {
    const Vec3 phi = rng.NormalVector<3>(0.8) * (i == 0 ? 1e-7 : 1.0);
    EXPECT_TRUE((LeftJacobian(phi) * LeftJacobianInverse(phi)).isIdentity(1e-9));
    EXPECT_TRUE((RightJacobian(phi) * RightJacobianInverse(phi)).isIdentity(1e-9));
  }
}

}  // namespace
}  // namespace perseus::so3

#include "perseus/geometry/se3.h"

#include <functional>

#include <gtest/gtest.h>

#include "perseus/geometry/numerical_derivative.h"
#include "perseus/geometry/test_util.h"
#include "perseus/util/testing.h"

namespace perseus {
namespace {

using testing::PoseNear;
using testing::RandomPose;

TEST(SE3, GroupLaws) {
  Rng rng = testing::TestRng();
  for (int i = 0; i < 50; ++i) {
    const SE3 a = RandomPose(rng, 10.0), b = RandomPose(rng, 10.0), c = RandomPose(rng, 10.0);
    EXPECT_TRUE(PoseNear((a * b) * c, a * (b * c), 1e-9, 1e-12));  // associativity
    EXPECT_TRUE(PoseNear(a * a.Inverse(), SE3::Identity(), 1e-9, 1e-12));
    EXPECT_TRUE(PoseNear(a.Inverse().Inverse(), a, 1e-9, 1e-12));
    EXPECT_TRUE(PoseNear((a * b).Inverse(), b.Inverse() * a.Inverse(), 1e-9, 1e-12));
    const Vec3 p = rng.NormalVector<3>(5.0);
    EXPECT_LT(((a * b) * p - a * (b * p)).norm(), 1e-9);
    EXPECT_LT((a.Matrix() * p.homogeneous() - (a * p).homogeneous()).norm(), 1e-9);
  }
}

TEST(SE3, ExpLogRoundTrip) {
  Rng rng = testing::TestRng();
  for (int i = 0; i < 200; ++i) {
    Vec6 xi;
    xi.head<3>() = rng.NormalVector<3>(20.0);
    xi.tail<3>() = rng.NormalVector<3>(0.9);
    if (xi.tail<3>().norm() > 3.0) xi.tail<3>() *= 3.0 / xi.tail<3>().norm();
    if (i < 5) xi *= 1e-9;
    EXPECT_LT((SE3::Exp(xi).Log() - xi).norm(), 1e-8) << xi.transpose();
  }
}

TEST(SE3, AdjointConjugatesExp) {
  Rng rng = testing::TestRng();
  for (int i = 0; i < 20; ++i) {
    const SE3 T = RandomPose(rng, 5.0);
    Vec6 xi;
    xi << rng.NormalVector<3>(1.0), rng.NormalVector<3>(0.3);
    EXPECT_TRUE(PoseNear(SE3::Exp(T.Adjoint() * xi), T * SE3::Exp(xi) * T.Inverse(), 1e-9, 1e-9));
  }
}

TEST(SE3, ActionJacobiansMatchNumericalDerivatives) {
  Rng rng = testing::TestRng();
  for (int i = 0; i < 20; ++i) {
    const SE3 T = RandomPose(rng, 5.0);
    const Vec3 p = rng.NormalVector<3>(10.0);
    std::function<Vec3(const Vec6&)> f_pose = [&](const Vec6& d) { return (SE3::Exp(d) * T) * p; };
    const Mat36 num_pose = NumericalJacobian<3, 6>(f_pose, Vec6::Zero());
    EXPECT_LT((T.ActionJacobianPose(p) - num_pose).norm(), 1e-6);
    std::function<Vec3(const Vec3&)> f_point = [&](const Vec3& q) { return T * q; };
    EXPECT_LT((T.ActionJacobianPoint() - NumericalJacobian<3, 3>(f_point, p)).norm(), 1e-6);
  }
}

TEST(SE3, FromMatrixProjectsNoisyRotation) {
  const SE3 T = SE3::Exp((Vec6() << 1, 2, 3, 0.1, 0.2, 0.3).finished());
  Mat4 m = T.Matrix();
  m(0, 1) += 1e-4;
  EXPECT_TRUE(PoseNear(SE3::FromMatrix(m), T, 1e-12, 1e-3));
  EXPECT_TRUE(SE3::FromMatrix(m).rotation_matrix().isUnitary(1e-12));
}

TEST(SE3, InterpolateEndpointsAndMidpoint) {
  Rng rng = testing::TestRng();
  const SE3 a = RandomPose(rng, 5.0, 0.5), b = RandomPose(rng, 5.0, 0.5);
  EXPECT_TRUE(PoseNear(Interpolate(a, b, 0.0), a, 1e-12, 1e-9));
  EXPECT_TRUE(PoseNear(Interpolate(a, b, 1.0), b, 1e-12, 1e-9));
  const SE3 mid = Interpolate(a, b, 0.5);
  EXPECT_LT((mid.translation() - 0.5 * (a.translation() + b.translation())).norm(), 1e-12);
  // Equal angular distance to both ends.
  EXPECT_NEAR((a.Inverse() * mid).RotationAngle(), (mid.Inverse() * b).RotationAngle(), 1e-9);
}

TEST(SE3, TumRoundTripUsesXyzwOrder) {
  const SE3 T(Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5), Vec3(1, 2, 3));
  const auto v = ToTum(T);
  EXPECT_DOUBLE_EQ(v[3], 0.5);  // qx
  EXPECT_DOUBLE_EQ(v[5], 0.5);  // qz
  EXPECT_DOUBLE_EQ(v[6], 0.5);  // qw last
  EXPECT_DOUBLE_EQ(v[4], -0.5);
  EXPECT_TRUE(PoseNear(FromTum(v), T, 1e-15, 1e-12));
}

}  // namespace
}  // namespace perseus

#include "perseus/geometry/sim3.h"

#include <functional>

#include <gtest/gtest.h>

#include "perseus/geometry/numerical_derivative.h"
#include "perseus/geometry/so3.h"
#include "perseus/geometry/test_util.h"
#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus {
namespace {

Sim3 RandomSim3(Rng& rng) {
  Vec7 xi;
  xi << rng.NormalVector<3>(5.0), rng.NormalVector<3>(0.7), rng.Normal(0.0, 0.5);
  return Sim3::Exp(xi);
}

bool SimNear(const Sim3& a, const Sim3& b, double tol) {
  return (a.Matrix() - b.Matrix()).norm() < tol;
}

TEST(Sim3, GroupLawsAndActions) {
  Rng rng = testing::TestRng();
  for (int i = 0; i < 50; ++i) {
    const Sim3 a = RandomSim3(rng), b = RandomSim3(rng), c = RandomSim3(rng);
    EXPECT_TRUE(SimNear((a * b) * c, a * (b * c), 1e-9));
    EXPECT_TRUE(SimNear(a * a.Inverse(), Sim3::Identity(), 1e-9));
    const Vec3 p = rng.NormalVector<3>(3.0);
    EXPECT_LT(((a * b) * p - a * (b * p)).norm(), 1e-9);
    EXPECT_LT((a.Matrix() * p.homogeneous() - (a * p).homogeneous()).norm(), 1e-9);
  }
}

TEST(Sim3, ExpLogRoundTripIncludingNearSingularCases) {
  Rng rng = testing::TestRng();
  for (int i = 0; i < 300; ++i) {
    Vec7 xi;
    xi << rng.NormalVector<3>(5.0), rng.NormalVector<3>(0.8), rng.Normal(0.0, 0.7);
    if (xi.segment<3>(3).norm() > 3.0) xi.segment<3>(3) *= 3.0 / xi.segment<3>(3).norm();
    if (i % 4 == 1) xi[6] *= 1e-8;             // sigma ~ 0
    if (i % 4 == 2) xi.segment<3>(3) *= 1e-8;  // theta ~ 0
    if (i % 4 == 3) xi.tail<4>() *= 1e-8;      // both
    EXPECT_LT((Sim3::Exp(xi).Log() - xi).norm(), 1e-7) << xi.transpose();
  }
}

TEST(Sim3, TranslationJacobianMatchesQuadrature) {
  // W = ∫0^1 e^{σu} Exp(φu) du, by the midpoint rule with many steps, in all regimes.
  const std::vector<std::pair<Vec3, double>> cases = {
      {Vec3(0.3, -0.5, 0.9), 0.4}, {Vec3(0.3, -0.5, 0.9), 1e-8}, {Vec3(1e-7, 0, 0), 0.6},
      {Vec3(1e-7, 0, 0), 1e-8},    {Vec3(0.0, 2.5, 0.5), -0.8},  {Vec3(0.2, 0.1, 0.0), 3e-7}};
  for (const auto& [phi, sigma] : cases) {
    Mat3 W = Mat3::Zero();
    constexpr int kSteps = 20000;
    for (int k = 0; k < kSteps; ++k) {
      const double u = (k + 0.5) / kSteps;
      W += std::exp(sigma * u) * so3::Exp(phi * u).toRotationMatrix() / kSteps;
    }
    EXPECT_LT((Sim3TranslationJacobian(phi, sigma) - W).norm(), 1e-7)
        << "phi " << phi.transpose() << " sigma " << sigma;
  }
}

TEST(Sim3, ActionJacobianMatchesNumericalDerivative) {
  Rng rng = testing::TestRng();
  for (int i = 0; i < 20; ++i) {
    const Sim3 S = RandomSim3(rng);
    const Vec3 p = rng.NormalVector<3>(4.0);
    std::function<Vec3(const Vec7&)> f = [&](const Vec7& d) { return (Sim3::Exp(d) * S) * p; };
    EXPECT_LT((S.ActionJacobianSim(p) - NumericalJacobian<3, 7>(f, Vec7::Zero())).norm(), 1e-6);
  }
}

TEST(Sim3, TransformPoseKeepsRigidityAndMapsCentre) {
  Rng rng = testing::TestRng();
  const Sim3 S = RandomSim3(rng);
  const SE3 world_from_cam = testing::RandomPose(rng, 3.0);
  const SE3 out = S.TransformPose(world_from_cam);
  EXPECT_LT((out.translation() - S * world_from_cam.translation()).norm(), 1e-12);
  // A point in front of the camera maps to the same point through either path, up to scale of
  // the offset: S * (T p) == out * (s p)... the camera-frame offset is scaled by s.
  const Vec3 p(0.1, -0.2, 1.0);
  EXPECT_LT((S * (world_from_cam * p) - out * (S.scale() * p)).norm(), 1e-9);
}

TEST(Sim3, NonPositiveScaleIsRejected) {
  EXPECT_THROW(Sim3(0.0, Mat3::Identity(), Vec3::Zero()), PreconditionError);
  EXPECT_THROW(Sim3(-1.0, Mat3::Identity(), Vec3::Zero()), PreconditionError);
}

}  // namespace
}  // namespace perseus

// Readable assertions for poses in tests (GTSAM/COLMAP style matchers).
#pragma once

#include <gtest/gtest.h>

#include "perseus/geometry/se3.h"
#include "perseus/geometry/sim3.h"
#include "perseus/util/random.h"

namespace perseus::testing {

inline ::testing::AssertionResult PoseNear(const SE3& a, const SE3& b, double tol_t,
                                           double tol_rad) {
  const SE3 d = a.Inverse() * b;
  const double dt = (a.translation() - b.translation()).norm();
  const double dr = d.RotationAngle();
  if (dt <= tol_t && dr <= tol_rad) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "poses differ by " << dt << " in translation (tol " << tol_t << ") and " << dr
         << " rad in rotation (tol " << tol_rad << ")";
}

inline SE3 RandomPose(Rng& rng, double translation_scale = 1.0, double angle_scale = 1.0) {
  Vec6 xi;
  xi.head<3>() = rng.NormalVector<3>(translation_scale);
  xi.tail<3>() = rng.NormalVector<3>(angle_scale);
  return SE3::Exp(xi);
}

}  // namespace perseus::testing

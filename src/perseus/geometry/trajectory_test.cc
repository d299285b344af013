#include "perseus/geometry/trajectory.h"

#include <gtest/gtest.h>

#include "perseus/geometry/test_util.h"
#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus {
namespace {

TEST(Trajectory, InterpolatesBetweenSamplesAndRefusesToExtrapolate) {
  Trajectory traj;
  const SE3 a(Eigen::Quaterniond::Identity(), Vec3(0, 0, 0));
  const SE3 b(Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Vec3::UnitZ())), Vec3(10, 0, 0));
  traj.Append(1'000'000'000, a);
  traj.Append(2'000'000'000, b);
  const auto mid = traj.At(1'250'000'000);
  ASSERT_TRUE(mid.has_value());
  EXPECT_NEAR(mid->translation().x(), 2.5, 1e-12);
  EXPECT_NEAR(mid->RotationAngle(), 0.1, 1e-12);
  EXPECT_TRUE(testing::PoseNear(*traj.At(2'000'000'000), b, 1e-12, 1e-12));
  EXPECT_FALSE(traj.At(999'999'999).has_value());
  EXPECT_FALSE(traj.At(2'000'000'001).has_value());
  EXPECT_DOUBLE_EQ(traj.PathLength(), 10.0);
}

TEST(Trajectory, RejectsNonIncreasingTimes) {
  Trajectory traj;
  traj.Append(5, SE3());
  EXPECT_THROW(traj.Append(5, SE3()), InputError);
  EXPECT_THROW(Trajectory({{3, SE3()}, {2, SE3()}}), InputError);
}

}  // namespace
}  // namespace perseus

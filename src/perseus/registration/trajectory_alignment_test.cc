#include "perseus/registration/trajectory_alignment.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "perseus/geometry/test_util.h"
#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus::registration {
namespace {

using ::testing::HasSubstr;

// An endoscope advancing along a gently curved lumen while looking around: base_from_cam over
// 10 s, sampled at 100 Hz.
SE3 CameraAt(double t_s) {
  const Vec3 p(300 + 4.0 * t_s, 20 * std::sin(0.1 * t_s), 150 + 0.3 * t_s * t_s);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.2 * std::sin(0.7 * t_s), Vec3::UnitX()) *
                             Eigen::AngleAxisd(0.15 * std::cos(0.5 * t_s), Vec3::UnitY()));
  return SE3(q, p);
}

const SE3 kEeFromCam(Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Vec3::UnitY())), Vec3(0, 0, 150));

Trajectory RobotLog(int64_t clock_offset_ns) {
  Trajectory log;
  for (int k = 0; k <= 1000; ++k) {
    const double t = k * 0.01;
    log.Append(static_cast<int64_t>(k) * 10'000'000 + clock_offset_ns,
               CameraAt(t) * kEeFromCam.Inverse());
  }
  return log;
}

// SLAM keyframes: the camera trajectory seen through an unknown similarity slam_from_base.
Trajectory SlamTrajectory(const Sim3& slam_from_base, Rng* rng, double noise) {
  Trajectory slam;
  for (int k = 5; k < 95; ++k) {
    const double t = k * 0.1;
    SE3 cam = slam_from_base.TransformPose(CameraAt(t));
    if (rng != nullptr) cam.translation() += rng->NormalVector<3>(noise);
    slam.Append(static_cast<int64_t>(k) * 100'000'000, cam);
  }
  return slam;
}

const Sim3 kSlamFromBase(1.0 / 42.0,
                         Eigen::Quaterniond(Eigen::AngleAxisd(1.1, Vec3(1, -1, 2).normalized())),
                         Vec3(0.5, -2.0, 7.0));

TEST(TrajectoryAlignment, RecoversAKnownSimilarity) {
  const TrajectoryAlignment a =
      AlignTrajectoryToRobot(SlamTrajectory(kSlamFromBase, nullptr, 0), RobotLog(0), kEeFromCam);
  const Sim3 truth = kSlamFromBase.Inverse();
  EXPECT_NEAR(a.base_from_slam.scale() / truth.scale(), 1.0, 1e-6);
  EXPECT_LT((a.base_from_slam.translation() - truth.translation()).norm(), 1e-3);
  EXPECT_LT(a.position_rmse_mm, 1e-3);
  EXPECT_EQ(a.num_inliers, 90);
}

TEST(TrajectoryAlignment, RecoversAKnownClockOffset) {
  const int64_t offset = 73'000'000;  // the robot clock runs 73 ms ahead
  TrajectoryAlignmentOptions options;
  options.estimate_time_offset = true;
  const TrajectoryAlignment a = AlignTrajectoryToRobot(SlamTrajectory(kSlamFromBase, nullptr, 0),
                                                       RobotLog(offset), kEeFromCam, options);
  EXPECT_NEAR(static_cast<double>(a.time_offset_ns), static_cast<double>(offset), 1.5e6);
  EXPECT_NEAR(a.base_from_slam.scale() * kSlamFromBase.scale(), 1.0, 1e-3);
  EXPECT_LT(a.position_rmse_mm, 0.05);
}

TEST(TrajectoryAlignment, TrimsOutlyingKeyframes) {
  Rng rng = perseus::testing::TestRng();
  Trajectory slam = SlamTrajectory(kSlamFromBase, &rng, 0.002);  // 0.08 mm noise in base units
  std::vector<StampedPose> poses = slam.poses();
  for (int k : {10, 40, 70}) poses[k].pose.translation() += Vec3(0.5, -0.3, 0.4);  // ~25 mm
  const TrajectoryAlignment a = AlignTrajectoryToRobot(Trajectory(poses), RobotLog(0), kEeFromCam);
  EXPECT_EQ(a.num_inliers, 87);
  EXPECT_FALSE(a.inliers[10]);
  EXPECT_NEAR(a.base_from_slam.scale() * kSlamFromBase.scale(), 1.0, 2e-3);
  EXPECT_LT(a.position_rmse_mm, 0.3);
}

TEST(TrajectoryAlignment, NearlyStraightPathStillGetsTheRotation) {
  // Positions on a straight line: only the orientations fix the roll about it.
  std::vector<SE3> src, dst;
  const Sim3 S(3.0, Eigen::Quaterniond(Eigen::AngleAxisd(0.8, Vec3(0.2, 0.9, 0.1).normalized())),
               Vec3(1, 2, 3));
  for (int i = 0; i < 30; ++i) {
    const SE3 p(Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * i, Vec3::UnitZ())),
                Vec3(0, 0, 0.1 * i));
    src.push_back(p);
    dst.push_back(S.TransformPose(p));
  }
  const TrajectoryAlignment a = AlignPoses(src, dst);
  EXPECT_TRUE(a.base_from_slam.rotation().isApprox(S.rotation(), 1e-9));
  EXPECT_NEAR(a.base_from_slam.scale(), 3.0, 1e-9);
}

TEST(TrajectoryAlignment, RobotLogWithoutOverlapIsAClearError) {
  try {
    AlignTrajectoryToRobot(SlamTrajectory(kSlamFromBase, nullptr, 0), RobotLog(60'000'000'000LL),
                           kEeFromCam);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("does not overlap the video"));
  }
}

// Per-sample robot noise averages down over the smoothing window while the motion (4 mm/s with
// curvature) passes: the smoothed position is closer to the truth than the log interpolated.
TEST(TrajectoryAlignment, SmoothedRobotPositionAveragesTheNoise) {
  Rng rng = testing::TestRng();
  const int64_t offset = 7'000'000;
  const Trajectory exact = RobotLog(offset);
  Trajectory noisy;
  for (const StampedPose& p : exact.poses()) {
    SE3 base_from_ee = p.pose;
    base_from_ee.translation() += rng.NormalVector<3>(0.15);
    noisy.Append(p.t_ns, base_from_ee);
  }
  double sq_smoothed = 0, sq_raw = 0;
  int n = 0;
  for (int k = 20; k < 980; k += 7) {
    const int64_t t = static_cast<int64_t>(k) * 10'000'000 + 3'000'000;  // between samples
    const Vec3 truth = CameraAt(t * 1e-9).translation();
    int samples = 0;
    const auto q = SmoothedRobotCameraPosition(noisy, kEeFromCam, t, offset, 150'000'000, &samples);
    ASSERT_TRUE(q.has_value());
    EXPECT_EQ(samples, 30);
    sq_smoothed += (*q - truth).squaredNorm();
    sq_raw += ((*noisy.At(t + offset) * kEeFromCam).translation() - truth).squaredNorm();
    ++n;
  }
  const double smoothed = std::sqrt(sq_smoothed / n), raw = std::sqrt(sq_raw / n);
  std::printf("robot position error: %.4f mm interpolated, %.4f mm smoothed (±0.15 s)\n", raw,
              smoothed);
  EXPECT_LT(smoothed, 0.3 * raw);
  // Without noise the line reproduces the motion (curvature over ±0.15 s: microns).
  const auto q =
      SmoothedRobotCameraPosition(exact, kEeFromCam, 5'000'000'000LL, offset, 150'000'000);
  ASSERT_TRUE(q.has_value());
  EXPECT_LT((*q - CameraAt(5.0).translation()).norm(), 0.01);
  // Outside the log: nothing.
  EXPECT_FALSE(SmoothedRobotCameraPosition(exact, kEeFromCam, 20'000'000'000LL, offset, 150'000'000)
                   .has_value());
}

}  // namespace
}  // namespace perseus::registration

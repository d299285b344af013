#include "perseus/registration/scale_drift.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "perseus/util/check.h"
#include "perseus/util/random.h"

namespace perseus::registration {
namespace {

using ::testing::HasSubstr;

// An endoscope going back and forth along a curved lumen for 30 s (base frame, mm).
Vec3 TruePosition(double t) {
  return Vec3(300 + 6.0 * std::sin(0.35 * t) + 0.2 * t, 20 + 2.0 * std::sin(0.21 * t),
              150 + 3.0 * std::cos(0.27 * t));
}
SE3 TrueCamera(double t) {
  return SE3(Eigen::Quaterniond(Eigen::AngleAxisd(0.2 * std::sin(0.3 * t), Vec3::UnitX())),
             TruePosition(t));
}
// The scale SLAM gets wrong, slowly: the true local scale over SLAM's (mm per SLAM unit, up to
// the global one).
double TrueDrift(double t) { return 1.0 + 0.04 * std::sin(2 * M_PI * t / 40.0); }

const SE3 kEeFromCam(Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Vec3::UnitY())), Vec3(0, 0, 150));
const Sim3 kSlamFromBase(1.0 / 40.0,
                         Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Vec3(1, 2, -1).normalized())),
                         Vec3(1.0, -3.0, 5.0));
constexpr int kFrames = 900;  // 30 s at 30 fps
constexpr int64_t kFrameNs = 33'333'333;

Trajectory RobotLog(Rng* rng, double noise_mm) {
  Trajectory log;
  for (int k = 0; k <= 3100; ++k) {
    const double t = k * 0.01;
    SE3 cam = TrueCamera(t);
    if (rng != nullptr) cam.translation() += rng->NormalVector<3>(noise_mm);
    log.Append(static_cast<int64_t>(k) * 10'000'000, cam * kEeFromCam.Inverse());
  }
  return log;
}

// SLAM's trajectory: every true step divided by the drift, seen through slam_from_base.
Trajectory DriftingSlam(bool drift) {
  Trajectory slam;
  Vec3 p = TruePosition(0);
  for (int i = 0; i < kFrames; ++i) {
    const double t = i * kFrameNs * 1e-9;
    if (i > 0) {
      const double tp = (i - 1) * kFrameNs * 1e-9;
      p += (TruePosition(t) - TruePosition(tp)) / (drift ? TrueDrift(0.5 * (t + tp)) : 1.0);
    }
    const SE3 cam(TrueCamera(t).rotation(), p);
    slam.Append(i * kFrameNs, kSlamFromBase.TransformPose(cam));
  }
  return slam;
}

double RmseToTruth(const Trajectory& slam, const ScaleDrift* drift, const Sim3& global) {
  double sum = 0;
  for (const StampedPose& p : slam.poses()) {
    const Sim3& S = drift != nullptr ? drift->At(p.t_ns) : global;
    sum += (S * p.pose.translation() - TruePosition(p.t_ns * 1e-9)).squaredNorm();
  }
  return std::sqrt(sum / slam.size());
}

// SLAM's trajectory, the robot log (noise_mm per axis; 0: exact), the one similarity between
// them and the scale drift fitted on top.
struct Fitted {
  Trajectory slam, robot;
  TrajectoryAlignment global;
  ScaleDrift drift;
};

Fitted Fit(bool drift, uint64_t seed, double noise_mm) {
  Rng rng(seed);
  Fitted f;
  f.slam = DriftingSlam(drift);
  f.robot = RobotLog(noise_mm > 0 ? &rng : nullptr, noise_mm);
  f.global = AlignTrajectoryToRobot(f.slam, f.robot, kEeFromCam);
  f.drift = FitScaleDrift(f.slam, f.robot, kEeFromCam, f.global);
  return f;
}

TEST(ScaleDrift, RecoversASlowlyDriftingScaleFromANoisyRobotLog) {
  const auto [slam, robot, global, drift] = Fit(true, 5, 0.2);

  // The local scale (mm per SLAM unit) follows the drift the global similarity cannot.
  const double truth_scale = 1.0 / kSlamFromBase.scale();
  double worst = 0;
  for (size_t i = 60; i + 60 < slam.size(); i += 30) {
    const double t = slam.poses()[i].t_ns * 1e-9;
    const double local = drift.base_from_slam[i].scale() / (truth_scale * TrueDrift(t));
    worst = std::max(worst, std::abs(local - 1.0));
  }
  EXPECT_LT(worst, 0.012);
  EXPECT_GT(drift.max_scale - drift.min_scale, 0.06);  // the truth spans 0.08
  // Much closer to the truth than the one similarity, and than the robot's own noise.
  const double before = RmseToTruth(slam, nullptr, global.base_from_slam);
  const double after = RmseToTruth(slam, &drift, global.base_from_slam);
  EXPECT_GT(before, 0.1);
  EXPECT_LT(after, 0.25 * before);
  EXPECT_LT(after, 0.03);
  EXPECT_LT(drift.rmse_after_mm, drift.rmse_before_mm);
  EXPECT_EQ(drift.num_pairs, kFrames);
  EXPECT_GT(drift.num_inliers, 0.97 * kFrames);
}

TEST(ScaleDrift, LeavesAConsistentScaleAlone) {
  const auto [slam, robot, global, drift] = Fit(false, 6, 0.2);
  // What 0.2 mm of robot noise leaves: about 1% either way.
  EXPECT_GT(drift.min_scale, 0.985);
  EXPECT_LT(drift.max_scale, 1.015);
  EXPECT_LT(RmseToTruth(slam, &drift, global.base_from_slam), 0.1);
}

TEST(ScaleDrift, EachPoseCarriesItsDepthWithTheLocalScale) {
  const auto [slam, robot, global, drift] = Fit(true, 0, 0);
  const StampedPose& kf = slam.poses()[400];
  const Sim3& S = drift.At(kf.t_ns);
  // The camera centre lands on the robot's camera; a point 0.3 SLAM units ahead lands
  // 0.3 × the local scale ahead of it, along the rotated ray.
  const Vec3 centre = S * kf.pose.translation();
  EXPECT_LT((centre - TruePosition(kf.t_ns * 1e-9)).norm(), 0.02);
  const Vec3 ray = kf.pose.rotation() * Vec3::UnitZ();
  const Vec3 point = S * (kf.pose.translation() + 0.3 * ray);
  EXPECT_NEAR((point - centre).norm(), 0.3 * S.scale(), 1e-9);
  EXPECT_NEAR((point - centre).normalized().dot(S.rotation_matrix() * ray), 1.0, 1e-12);
  // Between poses, the nearest one's.
  EXPECT_EQ(&drift.At(kf.t_ns + kFrameNs / 3), &S);
  EXPECT_EQ(&drift.At(kf.t_ns + 2 * kFrameNs / 3), &drift.At(slam.poses()[401].t_ns));
  EXPECT_EQ(&drift.At(-5), &drift.base_from_slam.front());
}

TEST(ScaleDrift, ARobotLogOutsideTheVideoIsAClearError) {
  const Trajectory slam = DriftingSlam(false);
  const Trajectory robot = RobotLog(nullptr, 0);
  TrajectoryAlignment global = AlignTrajectoryToRobot(slam, robot, kEeFromCam);
  global.time_offset_ns = 100'000'000'000;  // 100 s: no overlap
  try {
    FitScaleDrift(slam, robot, kEeFromCam, global);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("only 0 SLAM poses fall inside the robot log"));
  }
}

// SLAM that lost its way: after 22 s its steps run backwards against the robot's. No smooth
// positive factor maps one onto the other (the best one leaves a third of the robot's samples
// far off); the fit says so instead of placing the map with it.
TEST(ScaleDrift, ASlamTrajectoryRunningAgainstTheRobotIsAClearError) {
  Trajectory slam;
  Vec3 p = TruePosition(0);
  for (int i = 0; i < kFrames; ++i) {
    const double t = i * kFrameNs * 1e-9;
    if (i > 0) {
      const Vec3 step = TruePosition(t) - TruePosition((i - 1) * kFrameNs * 1e-9);
      p += t < 22.0 ? step : Vec3(-step);
    }
    slam.Append(i * kFrameNs, kSlamFromBase.TransformPose(SE3(TrueCamera(t).rotation(), p)));
  }
  const Trajectory robot = RobotLog(nullptr, 0);
  const TrajectoryAlignment global = AlignTrajectoryToRobot(slam, robot, kEeFromCam);
  try {
    FitScaleDrift(slam, robot, kEeFromCam, global);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("does not follow the robot's"));
  }
}

}  // namespace
}  // namespace perseus::registration

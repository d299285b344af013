#include "perseus/eval/trajectory_metrics.h"

#include <cmath>

#include <gtest/gtest.h>

#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus::eval {
namespace {

// A smooth ground-truth camera path (mm) sampled every 40 ms from t0.
Trajectory GroundTruth(int n, int64_t t0 = 1'000'000'000) {
  Trajectory t;
  for (int i = 0; i < n; ++i) {
    const double s = i * 0.05;
    const Vec3 p(20 * std::sin(s), 10 * std::cos(0.7 * s), 2.0 * i);
    const Eigen::Quaterniond q(
        Eigen::AngleAxisd(0.3 * std::sin(s), Vec3(0.2, 1, 0.1).normalized()));
    t.Append(t0 + i * 40'000'000LL, SE3(q, p));
  }
  return t;
}

// The estimate = the ground truth seen through an unknown similarity (monocular SLAM's arbitrary
// scale and frame), optionally with position noise (mm before the similarity) and a time shift.
Trajectory Estimate(const Trajectory& gt, const Sim3& est_from_gt, Rng* rng, double noise_mm,
                    int64_t shift_ns = 0) {
  Trajectory t;
  for (const auto& p : gt.poses()) {
    SE3 pose = p.pose;
    if (rng) pose.translation() += rng->NormalVector<3>(noise_mm);
    t.Append(p.t_ns + shift_ns, est_from_gt.TransformPose(pose));
  }
  return t;
}

const Sim3 kEstFromGt(0.013,
                      Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Vec3(1, -1, 2).normalized())),
                      Vec3(0.3, -2, 5));

TEST(TrajectoryMetrics, DefaultOptionsAreValid) { EXPECT_TRUE(TrajectoryMetricsOptions().Check()); }

TEST(TrajectoryMetrics, ExactSimilarityGivesZeroError) {
  const Trajectory gt = GroundTruth(100);
  const TrajectoryMetrics m = ComputeTrajectoryMetrics(Estimate(gt, kEstFromGt, nullptr, 0), gt);
  EXPECT_EQ(m.num_pairs, 100);
  EXPECT_LT(m.ate_rmse, 1e-6);
  EXPECT_LT(m.rpe_trans_rmse, 1e-6);
  EXPECT_LT(m.rpe_rot_rmse_deg, 1e-6);
  EXPECT_NEAR(m.alignment_scale, 1.0 / 0.013, 1e-6);
  EXPECT_NEAR(m.path_length_ratio, 0.013, 1e-9);
  EXPECT_NEAR(m.overlap_s, 99 * 0.04, 1e-9);
}

TEST(TrajectoryMetrics, NoiseGivesTheExpectedAte) {
  Rng rng = testing::TestRng();
  const Trajectory gt = GroundTruth(2000);
  const double sigma = 0.5;  // mm per axis
  const TrajectoryMetrics m = ComputeTrajectoryMetrics(Estimate(gt, kEstFromGt, &rng, sigma), gt);
  EXPECT_NEAR(m.ate_rmse, std::sqrt(3.0) * sigma, 0.05);
  EXPECT_NEAR(m.alignment_scale, 1.0 / 0.013, 0.01 / 0.013);
}

TEST(TrajectoryMetrics, Se3AlignmentExposesAWrongScale) {
  const Trajectory gt = GroundTruth(100);
  TrajectoryMetricsOptions options;
  options.with_scale = false;
  const Sim3 rigid(1.0, Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Vec3::UnitZ())), Vec3(1, 2, 3));
  EXPECT_LT(ComputeTrajectoryMetrics(Estimate(gt, rigid, nullptr, 0), gt, options).ate_rmse, 1e-6);
  const Sim3 scaled(0.9, Eigen::Quaterniond::Identity(), Vec3::Zero());
  const TrajectoryMetrics m =
      ComputeTrajectoryMetrics(Estimate(gt, scaled, nullptr, 0), gt, options);
  EXPECT_GT(m.ate_rmse, 1.0);
  EXPECT_DOUBLE_EQ(m.alignment_scale, 1.0);
}

TEST(TrajectoryMetrics, InterpolationAndNearestAssociation) {
  const Trajectory gt = GroundTruth(100);
  // Estimated poses 10 ms after the ground-truth samples.
  const Trajectory est = Estimate(gt, Sim3(), nullptr, 0, 10'000'000);
  TrajectoryMetricsOptions nearest;
  nearest.association = TimeAssociation::kNearest;
  nearest.max_time_difference_ns = 5'000'000;
  EXPECT_THROW(AssociateByTime(est, gt, nearest), InputError);  // nothing within 5 ms
  nearest.max_time_difference_ns = 15'000'000;
  EXPECT_EQ(AssociateByTime(est, gt, nearest).size(), 100u);
  // Interpolation drops the last estimated pose (after the ground truth ends).
  EXPECT_EQ(AssociateByTime(est, gt, {}).size(), 99u);
}

TEST(TrajectoryMetrics, NonOverlappingTimestampsAreAClearError) {
  const Trajectory gt = GroundTruth(50);
  const Trajectory est = Estimate(gt, kEstFromGt, nullptr, 0, 1'000'000'000'000LL);
  try {
    ComputeTrajectoryMetrics(est, gt);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("do not overlap in time"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ComputeTrajectoryMetrics(Trajectory(), gt), InputError);
}

}  // namespace
}  // namespace perseus::eval

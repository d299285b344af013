#include "perseus/registration/hand_eye.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "perseus/geometry/test_util.h"
#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus::registration {
namespace {

using perseus::testing::PoseNear;

// An endoscope held 150 mm along the shaft, slightly tilted.
SE3 TrueEeFromCam() {
  return SE3(Eigen::Quaterniond(Eigen::AngleAxisd(0.15, Vec3(0.3, 1, 0.2).normalized())),
             Vec3(2.0, -3.5, 150.0));
}

// Robot poses that rotate the tool about varied axes (as a calibration sequence does), the
// camera poses they imply in a world frame `world_from_base`, with optional noise.
void MakeSequence(Rng& rng, int n, double noise_mm, double noise_deg, double camera_scale,
                  std::vector<SE3>* base_from_ee, std::vector<SE3>* world_from_cam) {
  const SE3 X = TrueEeFromCam();
  const SE3 world_from_base(Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Vec3::UnitZ())),
                            Vec3(-400, 120, 30));
  for (int i = 0; i < n; ++i) {
    Vec6 xi;
    xi << rng.NormalVector<3>(30.0) + Vec3(500, 0, 300),
        rng.NormalVector<3>(0.4);  // ±23° tool rotations
    const SE3 ee = SE3::Exp(xi);
    base_from_ee->push_back(ee);
    SE3 cam = world_from_base * ee * X;
    Vec6 noise;
    noise << rng.NormalVector<3>(noise_mm), rng.NormalVector<3>(noise_deg * M_PI / 180.0);
    cam = cam * SE3::Exp(noise);  // noise in the camera frame
    world_from_cam->push_back(SE3(cam.rotation(), cam.translation() / camera_scale));
  }
}

TEST(HandEye, RecoversExactTransformWithoutNoiseAndAgreesWithOpenCv) {
  Rng rng = perseus::testing::TestRng();
  std::vector<SE3> robot, camera;
  MakeSequence(rng, 20, 0, 0, 1.0, &robot, &camera);
  const HandEyeResult r = CalibrateHandEye(robot, camera);
  EXPECT_TRUE(PoseNear(r.ee_from_cam, TrueEeFromCam(), 1e-6, 1e-9));
  EXPECT_LT(r.translation_rmse_mm, 1e-6);

  std::vector<cv::Mat> R_g2b, t_g2b, R_t2c, t_t2c;
  for (size_t i = 0; i < robot.size(); ++i) {
    cv::Mat R, t, R2, t2;
    cv::eigen2cv(robot[i].rotation_matrix(), R);
    cv::eigen2cv(Eigen::Vector3d(robot[i].translation()), t);
    const SE3 c = camera[i].Inverse();
    cv::eigen2cv(c.rotation_matrix(), R2);
    cv::eigen2cv(Eigen::Vector3d(c.translation()), t2);
    R_g2b.push_back(R);
    t_g2b.push_back(t);
    R_t2c.push_back(R2);
    t_t2c.push_back(t2);
  }
  cv::Mat R_cv, t_cv;
  cv::calibrateHandEye(R_g2b, t_g2b, R_t2c, t_t2c, R_cv, t_cv, cv::CALIB_HAND_EYE_PARK);
  Eigen::Matrix3d R_eigen;
  Eigen::Vector3d t_eigen;
  cv::cv2eigen(R_cv, R_eigen);
  cv::cv2eigen(t_cv, t_eigen);
  EXPECT_TRUE(PoseNear(r.ee_from_cam, SE3(R_eigen, t_eigen), 1e-4, 1e-6));
}

TEST(HandEye, WithinHalfMillimetreAndTwoTenthsOfADegreeUnderKinematicNoise) {
  Rng rng = perseus::testing::TestRng();
  std::vector<SE3> robot, camera;
  MakeSequence(rng, 60, 0.2, 0.1, 1.0, &robot, &camera);
  const HandEyeResult r = CalibrateHandEye(robot, camera);
  EXPECT_TRUE(PoseNear(r.ee_from_cam, TrueEeFromCam(), 0.5, 0.2 * M_PI / 180.0));
  EXPECT_GT(r.num_motions, 40);
  EXPECT_GT(r.translation_rmse_mm, 0.05);  // the noise shows in the residuals
}

TEST(HandEye, EstimatesTheScaleOfANonMetricTrajectory) {
  Rng rng = perseus::testing::TestRng();
  std::vector<SE3> robot, camera;
  MakeSequence(rng, 30, 0.0, 0.0, 37.0, &robot, &camera);  // camera in units of 37 mm
  HandEyeOptions options;
  options.estimate_scale = true;
  const HandEyeResult r = CalibrateHandEye(robot, camera, options);
  EXPECT_NEAR(r.scale, 37.0, 1e-6);
  EXPECT_TRUE(PoseNear(r.ee_from_cam, TrueEeFromCam(), 1e-5, 1e-8));
}

TEST(HandEye, RotationAboutASingleAxisIsRejected) {
  std::vector<SE3> robot, camera;
  for (int i = 0; i < 10; ++i) {
    const SE3 ee(Eigen::Quaterniond(Eigen::AngleAxisd(0.2 * i, Vec3::UnitZ())), Vec3(i, 0, 0));
    robot.push_back(ee);
    camera.push_back(ee * TrueEeFromCam());
  }
  EXPECT_THROW(CalibrateHandEye(robot, camera), InputError);
}

TEST(HandEye, InterpolatesTheRobotLogAtCameraTimes) {
  Rng rng = perseus::testing::TestRng();
  std::vector<SE3> robot, camera;
  MakeSequence(rng, 12, 0, 0, 1.0, &robot, &camera);
  // Robot log at the camera instants plus samples in between (1 ms after each), on a clock
  // 40 ms ahead of the camera.
  Trajectory log, cam_traj;
  const int64_t offset = 40'000'000;
  for (size_t i = 0; i < robot.size(); ++i) {
    const int64_t t = 1'000'000'000LL * static_cast<int64_t>(i + 1);
    cam_traj.Append(t, camera[i]);
    log.Append(t + offset - 1'000'000, robot[i]);
    log.Append(t + offset, robot[i]);
    log.Append(t + offset + 1'000'000, robot[i]);
  }
  const HandEyeResult r = CalibrateHandEye(log, cam_traj, offset);
  EXPECT_EQ(r.num_poses, 12);
  EXPECT_TRUE(PoseNear(r.ee_from_cam, TrueEeFromCam(), 1e-6, 1e-9));
  // Without the offset nothing is close enough in time to interpolate across the 1 s gaps.
  EXPECT_THROW(CalibrateHandEye(log, cam_traj, 0), InputError);
}

}  // namespace
}  // namespace perseus::registration

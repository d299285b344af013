// The hand-eye test on the simulator: the robot holds the endoscope over a fixed
// checkerboard (calib/ images and calib/robot.csv, with kinematic noise), the board poses come
// from the images through the calibrated fisheye, and AX = XB must recover the hidden
// ee_from_cam (handeye_gt.yaml) within 0.5 mm and 0.2°.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "perseus/camera/calibration_io.h"
#include "perseus/io/dataset.h"
#include "perseus/io/robot_log_io.h"
#include "perseus/io/transform_io.h"
#include "perseus/registration/board_poses.h"
#include "perseus/registration/hand_eye.h"
#include "perseus/sim/dataset.h"
#include "perseus/util/check.h"
#include "perseus/util/testing.h"

#include <opencv2/imgcodecs.hpp>

namespace perseus::registration {
namespace {

namespace fs = std::filesystem;

TEST(HandEyeOnSimulator, RecoversTheHiddenTransformFromCheckerboardViews) {
  const std::string dir = testing::TempDir() + "/data";
  sim::SimulatorOptions o;
  o.frames = 2;
  o.mesh_spacing_mm = 1.0;
  o.calib_images = 20;
  o.seed = 5;
  sim::WriteDataset(o, dir);

  const auto camera = ReadCameraCalibration(dir + "/camera.yaml").camera;
  const DatasetMeta meta = Dataset::Open(dir).meta();
  CheckerboardOptions board;
  board.cols = meta.board_cols;
  board.rows = meta.board_rows;
  board.square_size = meta.board_square_mm;
  const Trajectory robot = ReadRobotLog(dir + "/calib/robot.csv");
  const BoardPoseSequence seq = EstimateBoardPoses(dir + "/calib", *camera, board, robot);
  int flipped = 0;
  for (const BoardView& v : seq.views) {
    flipped += v.flipped;
    if (!v.used) std::printf("  %s: %s\n", v.image.c_str(), v.reason.c_str());
  }
  std::printf("%zu of %zu views posed (%d listed from the far end and fixed)\n",
              seq.board_from_cam.size(), seq.views.size(), flipped);
  ASSERT_GE(seq.board_from_cam.size(), 8u);

  const HandEyeResult r = CalibrateHandEye(robot, seq.board_from_cam, 0);
  const SE3 truth = ReadRigidTransformYaml(dir + "/handeye_gt.yaml", "ee_from_cam");
  const SE3 err = truth.Inverse() * r.ee_from_cam;
  const double t_err = err.translation().norm();
  const double r_err = Eigen::AngleAxisd(err.rotation_matrix()).angle() * 180.0 / M_PI;
  std::printf(
      "hand-eye from %d poses, %d motions: %.3f mm, %.4f deg from the truth "
      "(residuals %.3f mm, %.4f deg)\n",
      r.num_poses, r.num_motions, t_err, r_err, r.translation_rmse_mm, r.rotation_rmse_deg);
  EXPECT_LT(t_err, 0.5);
  EXPECT_LT(r_err, 0.2);
}

TEST(HandEyeOnSimulator, ImagesWithoutTimesMustMatchTheRobotLogOneToOne) {
  const std::string dir = testing::TempDir() + "/views";
  fs::create_directories(dir);
  const cv::Mat blank(64, 64, CV_8UC3, cv::Scalar::all(128));
  for (int i = 0; i < 3; ++i) cv::imwrite(dir + "/00000" + std::to_string(i) + ".png", blank);
  Trajectory robot;
  for (int i = 0; i < 5; ++i) robot.Append(i * 1'000'000'000LL, SE3());
  const PinholeCamera camera(64, 64, 50, 50, 32, 32);
  try {
    EstimateBoardPoses(dir, camera, CheckerboardOptions(), robot);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("3 images and 5 robot poses"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace perseus::registration

#include "perseus/camera/calibration_io.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus {
namespace {

using ::testing::HasSubstr;

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

std::string ErrorOf(const std::string& path) {
  try {
    ReadCameraCalibration(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

const char* kGood = R"(%YAML:1.0
---
model: fisheye
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 260., 0., 321.5, 0., 262., 238.7, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 4
   dt: d
   data: [ -0.032, 0.0071, -0.0043, 0.0009 ]
rms_px: 0.21
)";

TEST(CalibrationIo, ReadsAndWritesRoundTrip) {
  const CameraCalibration calib = ReadCameraCalibration(WriteFile("cam.yaml", kGood));
  ASSERT_NE(calib.camera, nullptr);
  EXPECT_EQ(calib.camera->type(), CameraModelType::kFisheye);
  EXPECT_DOUBLE_EQ(calib.camera->fx(), 260.0);
  EXPECT_DOUBLE_EQ(calib.camera->cy(), 238.7);
  EXPECT_DOUBLE_EQ(calib.camera->distortion()[3], 0.0009);
  EXPECT_DOUBLE_EQ(calib.rms_px, 0.21);

  const std::string out = testing::TempDir() + "/out.yaml";
  WriteCameraCalibration(out, *calib.camera, 0.21);
  const CameraCalibration again = ReadCameraCalibration(out);
  EXPECT_EQ(again.camera->K(), calib.camera->K());
  EXPECT_EQ(again.camera->distortion(), calib.camera->distortion());
  EXPECT_EQ(again.camera->width(), 640);
}

TEST(CalibrationIo, PinholeWithFiveCoefficients) {
  Eigen::Matrix<double, 5, 1> d;
  d << 0.1, -0.01, 0.001, 0.002, 0.0003;
  const PinholeCamera cam(384, 384, 200, 201, 191.5, 190.5, d);
  const std::string path = testing::TempDir() + "/pin.yaml";
  WriteCameraCalibration(path, cam);
  const CameraCalibration calib = ReadCameraCalibration(path);
  EXPECT_EQ(calib.camera->type(), CameraModelType::kPinhole);
  EXPECT_EQ(calib.camera->distortion(), cam.distortion());
  EXPECT_EQ(calib.rms_px, -1.0);
}

TEST(CalibrationIo, MissingFileNamesIt) {
  EXPECT_THAT(ErrorOf("/no/such/camera.yaml"), HasSubstr("/no/such/camera.yaml"));
}

TEST(CalibrationIo, MissingFieldIsNamed) {
  std::string text = kGood;
  text.replace(text.find("image_height: 480\n"), 18, "");
  EXPECT_THAT(ErrorOf(WriteFile("a.yaml", text)), HasSubstr("missing field 'image_height'"));
}

TEST(CalibrationIo, WrongMatrixSizeIsNamed) {
  std::string text = kGood;
  text.replace(text.find("rows: 3\n   cols: 3"), 18, "rows: 1\n   cols: 9");
  const std::string msg = ErrorOf(WriteFile("b.yaml", text));
  EXPECT_THAT(msg, HasSubstr("camera_matrix must be 3x3"));
  EXPECT_THAT(msg, HasSubstr("b.yaml"));
}

TEST(CalibrationIo, NonPositiveFocalLengthIsNamed) {
  std::string text = kGood;
  text.replace(text.find("260."), 4, "-26.");
  EXPECT_THAT(ErrorOf(WriteFile("c.yaml", text)), HasSubstr("focal lengths must be positive"));
}

TEST(CalibrationIo, WrongCoefficientCountAndModelAreNamed) {
  std::string text = kGood;
  text.replace(text.find("cols: 4"), 7, "cols: 3");
  text.replace(text.find(", 0.0009 ]"), 10, " ]");
  EXPECT_THAT(ErrorOf(WriteFile("d.yaml", text)), HasSubstr("needs 4 (k1..k4), found 3"));
  std::string text2 = kGood;
  text2.replace(text2.find("fisheye"), 7, "omnidir");
  EXPECT_THAT(ErrorOf(WriteFile("e.yaml", text2)), HasSubstr("found 'omnidir'"));
}

TEST(CalibrationIo, GarbageIsAClearError) {
  const std::string msg = ErrorOf(WriteFile("f.yaml", "{{{ not yaml at all ]]]"));
  EXPECT_THAT(msg, HasSubstr("f.yaml"));
}

}  // namespace
}  // namespace perseus

// The camera calibration file (DESIGN §4): OpenCV FileStorage YAML with
//   model: pinhole | fisheye
//   image_width, image_height: int
//   camera_matrix: 3×3
//   distortion_coefficients: 1×4 (fisheye k1..k4) or 1×5 (pinhole k1 k2 p1 p2 k3)
//   rms_px: reprojection RMS of the calibration (optional when reading)
#pragma once

#include <memory>
#include <string>

#include "perseus/camera/camera_model.h"

namespace perseus {

struct CameraCalibration {
  std::unique_ptr<CameraModel> camera;
  double rms_px = -1.0;  // -1 when the file does not say
};

// Reads and validates; throws InputError naming the file and the field on any problem.
CameraCalibration ReadCameraCalibration(const std::string& path);

// Writes atomically.
void WriteCameraCalibration(const std::string& path, const CameraModel& camera,
                            double rms_px = -1.0);

// Builds a camera from a model name and parameters (the same validation as the reader; `where`
// prefixes error messages).
std::unique_ptr<CameraModel> CreateCamera(const std::string& model, int width, int height,
                                          const Eigen::Matrix3d& K, const Eigen::VectorXd& dist,
                                          const std::string& where = "camera");

}  // namespace perseus

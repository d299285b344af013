#include "perseus/camera/calibration_io.h"

#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus {

std::unique_ptr<CameraModel> CreateCamera(const std::string& model, int width, int height,
                                          const Eigen::Matrix3d& K, const Eigen::VectorXd& dist,
                                          const std::string& where) {
  PERSEUS_CHECK(width > 0 && height > 0,
                "{}: image_width and image_height must be positive, found {}x{}", where, width,
                height);
  PERSEUS_CHECK(K.allFinite(), "{}: camera_matrix has non-finite entries", where);
  PERSEUS_CHECK(K(0, 0) > 0 && K(1, 1) > 0,
                "{}: camera_matrix: focal lengths must be positive, found fx = {}, fy = {}", where,
                K(0, 0), K(1, 1));
  PERSEUS_CHECK(std::abs(K(1, 0)) + std::abs(K(2, 0)) + std::abs(K(2, 1)) < 1e-12 &&
                    std::abs(K(2, 2) - 1.0) < 1e-12,
                "{}: camera_matrix must have the form [fx 0 cx; 0 fy cy; 0 0 1]", where);
  PERSEUS_CHECK(std::abs(K(0, 1)) < 1e-9,
                "{}: camera_matrix: skew is not supported, found K(0,1) = {}", where, K(0, 1));
  PERSEUS_CHECK(dist.allFinite(), "{}: distortion_coefficients has non-finite entries", where);
  if (model == "fisheye") {
    PERSEUS_CHECK(dist.size() == 4,
                  "{}: distortion_coefficients: the fisheye model needs 4 (k1..k4), found {}",
                  where, dist.size());
    return std::make_unique<FisheyeCamera>(width, height, K(0, 0), K(1, 1), K(0, 2), K(1, 2), dist);
  }
  if (model == "pinhole") {
    PERSEUS_CHECK(dist.size() == 0 || dist.size() == 4 || dist.size() == 5,
                  "{}: distortion_coefficients: the pinhole model needs 5 (k1 k2 p1 p2 k3), "
                  "found {}",
                  where, dist.size());
    Eigen::Matrix<double, 5, 1> d = Eigen::Matrix<double, 5, 1>::Zero();
    d.head(dist.size()) = dist;
    return std::make_unique<PinholeCamera>(width, height, K(0, 0), K(1, 1), K(0, 2), K(1, 2), d);
  }
  PERSEUS_THROW_INPUT("{}: model: expected 'pinhole' or 'fisheye', found '{}'", where, model);
}

CameraCalibration ReadCameraCalibration(const std::string& path) {
  CheckFileExists(path, "camera calibration");
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception& e) {
    PERSEUS_THROW_INPUT("{}: not a valid OpenCV YAML file ({})", path, e.msg);
  }
  PERSEUS_CHECK(fs.isOpened(), "{}: cannot be parsed as an OpenCV YAML file", path);

  auto require = [&](const char* field) {
    cv::FileNode node = fs[field];
    PERSEUS_CHECK(!node.empty() && !node.isNone(), "{}: missing field '{}'", path, field);
    return node;
  };
  auto read_int = [&](const char* field) {
    cv::FileNode node = require(field);
    PERSEUS_CHECK(node.isInt(), "{}: field '{}' must be an integer", path, field);
    return static_cast<int>(node);
  };
  auto read_matrix = [&](const char* field) {
    cv::Mat m;
    try {
      require(field) >> m;
    } catch (const cv::Exception& e) {
      PERSEUS_THROW_INPUT("{}: field '{}' is not an OpenCV matrix ({})", path, field, e.msg);
    }
    PERSEUS_CHECK(!m.empty(), "{}: field '{}' is not an OpenCV matrix (!!opencv-matrix)", path,
                  field);
    m.convertTo(m, CV_64F);
    return m;
  };

  cv::FileNode model_node = require("model");
  PERSEUS_CHECK(model_node.isString(), "{}: field 'model' must be a string", path);
  const std::string model = static_cast<std::string>(model_node);
  const int width = read_int("image_width");
  const int height = read_int("image_height");
  const cv::Mat K = read_matrix("camera_matrix");
  PERSEUS_CHECK(K.rows == 3 && K.cols == 3, "{}: camera_matrix must be 3x3, found {}x{}", path,
                K.rows, K.cols);
  const cv::Mat D = read_matrix("distortion_coefficients");
  PERSEUS_CHECK(D.rows == 1 || D.cols == 1,
                "{}: distortion_coefficients must be a vector, found {}x{}", path, D.rows, D.cols);
  Eigen::Matrix3d k_eigen;
  cv::cv2eigen(K, k_eigen);
  Eigen::VectorXd d_eigen(D.total());
  for (int i = 0; i < static_cast<int>(D.total()); ++i) d_eigen[i] = D.at<double>(i);

  CameraCalibration calib;
  calib.camera = CreateCamera(model, width, height, k_eigen, d_eigen, path);
  cv::FileNode rms = fs["rms_px"];
  if (!rms.empty() && rms.isReal()) calib.rms_px = static_cast<double>(rms);
  return calib;
}

void WriteCameraCalibration(const std::string& path, const CameraModel& camera, double rms_px) {
  WriteFileAtomically(path, [&](const std::string& tmp) {
    cv::FileStorage fs(tmp, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    PERSEUS_CHECK(fs.isOpened(), "{}: cannot open for writing", path);
    fs << "model" << camera.name();
    fs << "image_width" << camera.width();
    fs << "image_height" << camera.height();
    cv::Mat K;
    cv::eigen2cv(camera.K(), K);
    fs << "camera_matrix" << K;
    const Eigen::VectorXd d = camera.distortion();
    cv::Mat D(1, static_cast<int>(d.size()), CV_64F);
    for (int i = 0; i < d.size(); ++i) D.at<double>(i) = d[i];
    fs << "distortion_coefficients" << D;
    if (rms_px >= 0) fs << "rms_px" << rms_px;
    fs.release();
  });
}

}  // namespace perseus

#include "perseus/io/transform_io.h"

#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus {

namespace {

cv::FileStorage OpenYaml(const std::string& path) {
  CheckFileExists(path, "transform file");
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception& e) {
    PERSEUS_THROW_INPUT("{}: not a valid OpenCV YAML file ({})", path, e.msg);
  }
  PERSEUS_CHECK(fs.isOpened(), "{}: cannot be parsed as YAML", path);
  return fs;
}

}  // namespace

void WriteTransformYaml(const std::string& path, const std::string& name, const Eigen::Matrix4d& m,
                        const std::map<std::string, double>& extra) {
  WriteFileAtomically(path, [&](const std::string& tmp) {
    cv::FileStorage fs(tmp, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    PERSEUS_CHECK(fs.isOpened(), "{}: cannot open for writing", path);
    cv::Mat cm;
    cv::eigen2cv(m, cm);
    fs << name << cm;
    for (const auto& [key, value] : extra) fs << key << value;
    fs.release();
  });
}

Eigen::Matrix4d ReadTransformYaml(const std::string& path, const std::string& name) {
  cv::FileStorage fs = OpenYaml(path);
  cv::FileNode node = fs[name];
  PERSEUS_CHECK(!node.empty() && !node.isNone(), "{}: missing field '{}'", path, name);
  cv::Mat m;
  try {
    node >> m;
  } catch (const cv::Exception& e) {
    PERSEUS_THROW_INPUT("{}: field '{}' is not an OpenCV matrix ({})", path, name, e.msg);
  }
  PERSEUS_CHECK(m.rows == 4 && m.cols == 4, "{}: field '{}' must be a 4x4 matrix, found {}x{}",
                path, name, m.rows, m.cols);
  m.convertTo(m, CV_64F);
  Eigen::Matrix4d out;
  cv::cv2eigen(m, out);
  PERSEUS_CHECK(out.allFinite(), "{}: field '{}' has non-finite entries", path, name);
  return out;
}

SE3 ReadRigidTransformYaml(const std::string& path, const std::string& name) {
  const Eigen::Matrix4d m = ReadTransformYaml(path, name);
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  const double orth = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  PERSEUS_CHECK(orth < 1e-4 && R.determinant() > 0,
                "{}: field '{}' is not a rigid transform (|RᵀR − I| = {:.3g}, det R = {:.4f})",
                path, name, orth, R.determinant());
  PERSEUS_CHECK((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() < 1e-9,
                "{}: field '{}': last row must be 0 0 0 1", path, name);
  return SE3::FromMatrix(m);
}

double ReadYamlScalar(const std::string& path, const std::string& name, double fallback) {
  cv::FileStorage fs = OpenYaml(path);
  cv::FileNode node = fs[name];
  if (node.empty() || node.isNone()) return fallback;
  PERSEUS_CHECK(node.isReal() || node.isInt(), "{}: field '{}' must be a number", path, name);
  return static_cast<double>(node);
}

}  // namespace perseus

#include "perseus/eval/placement.h"

#include <cmath>
#include <optional>

#include <yaml-cpp/yaml.h>

#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus::eval {

Sim3 SimilarityFromMatrix(const Eigen::Matrix4d& m, const std::string& where) {
  PERSEUS_CHECK(m.allFinite(), "{}: non-finite entries", where);
  PERSEUS_CHECK((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() < 1e-9,
                "{}: last row must be 0 0 0 1", where);
  const Eigen::Matrix3d A = m.topLeftCorner<3, 3>();
  const double det = A.determinant();
  PERSEUS_CHECK(det > 0, "{}: expected a similarity with det > 0, found det = {:.6g}", where, det);
  const double s = std::cbrt(det);
  const Eigen::Matrix3d R = A / s;
  const double orth = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  PERSEUS_CHECK(orth < 1e-4,
                "{}: not a similarity (rotation × scale): |RᵀR − I| = {:.3g} after removing the "
                "scale {:.6g}",
                where, orth, s);
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d R_clean = svd.matrixU() * svd.matrixV().transpose();
  return Sim3(s, R_clean, m.topRightCorner<3, 1>());
}

namespace {

Eigen::MatrixXd ReadMatrix(const cv::FileNode& node, const std::string& where) {
  // A plain YAML list of rows ([[a, b, c, d], ...], as yaml-cpp writes meta.yaml).
  if (node.isSeq() && node.size() > 0 && node[0].isSeq()) {
    const int rows = static_cast<int>(node.size());
    const int cols = static_cast<int>(node[0].size());
    Eigen::MatrixXd out(rows, cols);
    for (int r = 0; r < rows; ++r) {
      PERSEUS_CHECK(node[r].isSeq() && static_cast<int>(node[r].size()) == cols,
                    "{}: row {} must have {} numbers", where, r, cols);
      for (int c = 0; c < cols; ++c) {
        const cv::FileNode v = node[r][c];
        PERSEUS_CHECK(v.isReal() || v.isInt(), "{}: entry ({}, {}) is not a number", where, r, c);
        out(r, c) = static_cast<double>(v);
      }
    }
    return out;
  }
  cv::Mat m;
  try {
    node >> m;
  } catch (const cv::Exception& e) {
    PERSEUS_THROW_INPUT("{}: not an OpenCV matrix ({})", where, e.msg);
  }
  PERSEUS_CHECK(!m.empty(), "{}: expected an OpenCV matrix (!!opencv-matrix) or a list of rows",
                where);
  m.convertTo(m, CV_64F);
  Eigen::MatrixXd out;
  cv::cv2eigen(m, out);
  return out;
}

// A simulated dataset's meta.yaml (yaml-cpp) is YAML that OpenCV's parser rejects (integer map
// keys) and keeps base_from_ct under `robot:`: a 4×4 list of rows named `field` at the top level
// or one level down, read with yaml-cpp. Empty when the file has no such field.
std::optional<Eigen::Matrix4d> ReadRowsWithYamlCpp(const std::string& path,
                                                   const std::string& field) {
  if (field.empty()) return std::nullopt;
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception&) {
    return std::nullopt;
  }
  if (!root.IsMap()) return std::nullopt;
  YAML::Node node = root[field];
  if (!node) {
    for (const auto& kv : root) {
      if (kv.second.IsMap() && kv.second[field]) {
        node = kv.second[field];
        break;
      }
    }
  }
  if (!node || !node.IsSequence() || node.size() != 4) return std::nullopt;
  Eigen::Matrix4d m;
  try {
    for (int r = 0; r < 4; ++r) {
      PERSEUS_CHECK(node[r].IsSequence() && node[r].size() == 4,
                    "{}: field '{}': row {} is not 4 numbers", path, field, r);
      for (int c = 0; c < 4; ++c) m(r, c) = node[r][c].as<double>();
    }
  } catch (const YAML::Exception&) {
    PERSEUS_THROW_INPUT("{}: field '{}' is not a 4x4 list of numbers", path, field);
  }
  return m;
}

}  // namespace

Sim3 ReadSimilarityYaml(const std::string& path, const std::string& field, bool invert) {
  CheckFileExists(path, "registration file");
  if (const auto m = ReadRowsWithYamlCpp(path, field)) {
    const Sim3 T = SimilarityFromMatrix(*m, path + ": field '" + field + "'");
    return invert ? T.Inverse() : T;
  }
  // OpenCV's parser wants its "%YAML:1.0" header; files written by yaml-cpp (meta.yaml) lack it.
  std::string text = ReadTextFile(path);
  if (text.rfind("%YAML", 0) != 0) text = "%YAML:1.0\n---\n" + text;
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception& e) {
    PERSEUS_THROW_INPUT("{}: not a valid YAML file ({})", path, e.msg);
  }
  PERSEUS_CHECK(fs.isOpened(), "{}: cannot be parsed as YAML", path);
  std::string name = field;
  if (name.empty()) {
    for (const char* candidate : {"ct_from_slam", "base_from_slam", "ct_from_map"}) {
      if (!fs[candidate].empty() && !fs[candidate].isNone()) {
        name = candidate;
        break;
      }
    }
    PERSEUS_CHECK(!name.empty(),
                  "{}: expected a field ct_from_slam, base_from_slam or ct_from_map, found none",
                  path);
  }
  const cv::FileNode node = fs[name];
  PERSEUS_CHECK(!node.empty() && !node.isNone(), "{}: missing field '{}'", path, name);
  const std::string where = path + ": field '" + name + "'";

  Sim3 T;
  if (node.isMap() && !node["scale"].empty()) {
    PERSEUS_CHECK(node["scale"].isReal() || node["scale"].isInt(), "{}: 'scale' must be a number",
                  where);
    const double s = static_cast<double>(node["scale"]);
    PERSEUS_CHECK(s > 0 && std::isfinite(s), "{}: expected scale > 0, found {}", where, s);
    const Eigen::MatrixXd R = ReadMatrix(node["R"], where + ": R");
    const Eigen::MatrixXd t = ReadMatrix(node["t"], where + ": t");
    PERSEUS_CHECK(R.rows() == 3 && R.cols() == 3, "{}: R must be 3x3, found {}x{}", where, R.rows(),
                  R.cols());
    PERSEUS_CHECK(t.size() == 3, "{}: t must have 3 entries, found {}", where, t.size());
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = s * R;
    m.topRightCorner<3, 1>() = Eigen::Map<const Eigen::Vector3d>(t.data());
    T = SimilarityFromMatrix(m, where);
  } else {
    const Eigen::MatrixXd m = ReadMatrix(node, where);
    PERSEUS_CHECK(m.rows() == 4 && m.cols() == 4, "{}: expected a 4x4 matrix, found {}x{}", where,
                  m.rows(), m.cols());
    T = SimilarityFromMatrix(m, where);
    const cv::FileNode top_scale = fs["scale"];
    if (!top_scale.empty() && (top_scale.isReal() || top_scale.isInt())) {
      const double s = static_cast<double>(top_scale);
      PERSEUS_CHECK(std::abs(s - T.scale()) <= 1e-6 * std::max(1.0, s),
                    "{}: the matrix has scale {:.9g} but the field 'scale' says {:.9g}; write the "
                    "scale into the matrix ([sR t])",
                    where, T.scale(), s);
    }
  }
  return invert ? T.Inverse() : T;
}

bool YamlHasField(const std::string& path, const std::string& name) {
  try {
    if (ReadRowsWithYamlCpp(path, name)) return true;
    std::string text = ReadTextFile(path);
    if (text.rfind("%YAML", 0) != 0) text = "%YAML:1.0\n---\n" + text;
    cv::FileStorage fs(
        text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    return fs.isOpened() && !fs[name].empty() && !fs[name].isNone();
  } catch (const std::exception&) {
    return false;
  }
}

PointCloud TransformCloud(const Sim3& T, const PointCloud& cloud) {
  PointCloud out = cloud;
  const Eigen::Matrix3f R = T.rotation_matrix().cast<float>();
  for (auto& p : out.points) p = (T * p.cast<double>()).cast<float>();
  for (auto& n : out.normals) n = R * n;
  return out;
}

}  // namespace perseus::eval

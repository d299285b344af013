#include "perseus/eval/keyframe_views_io.h"

#include <cmath>
#include <filesystem>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus::eval {

namespace fs = std::filesystem;

namespace {

std::string MaskName(int index) { return fmt::format("{:06d}.png", index); }

double Number(const nlohmann::json& j, const char* key, const std::string& where) {
  PERSEUS_CHECK(j.contains(key) && j[key].is_number(), "{}: expected a number '{}'", where, key);
  return j[key].get<double>();
}

}  // namespace

std::string FindKeyframesFolder(const std::string& run_dir) {
  for (const fs::path& p : {fs::path(run_dir), fs::path(run_dir) / "keyframes"}) {
    if (fs::exists(p / "keyframes.json")) return p.string();
  }
  return {};
}

namespace {

PinholeCamera ReadCamera(const nlohmann::json& c, const std::string& where) {
  PERSEUS_CHECK(c.is_object(), "{}: expected an object", where);
  const int w = static_cast<int>(Number(c, "width", where));
  const int h = static_cast<int>(Number(c, "height", where));
  PERSEUS_CHECK(w > 0 && h > 0, "{}: expected a positive size, found {}x{}", where, w, h);
  return PinholeCamera(w, h, Number(c, "fx", where), Number(c, "fy", where), Number(c, "cx", where),
                       Number(c, "cy", where));
}

SE3 ReadPose(const nlohmann::json& j, const std::string& where) {
  PERSEUS_CHECK(j.is_array() && (j.size() == 16 || j.size() == 7),
                "{}: expected 'world_from_cam' as 16 numbers (row-major 4x4) or 7 (tx ty tz qx "
                "qy qz qw)",
                where);
  std::vector<double> v;
  for (size_t i = 0; i < j.size(); ++i) {
    PERSEUS_CHECK(j[i].is_number(), "{}: world_from_cam[{}] is not a number", where, i);
    v.push_back(j[i].get<double>());
  }
  if (v.size() == 7) {
    const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    PERSEUS_CHECK(std::abs(q.norm() - 1.0) < 1e-3, "{}: world_from_cam quaternion is not unit",
                  where);
    return SE3(q.normalized(), Vec3(v[0], v[1], v[2]));
  }
  Mat4 m;
  for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = v[i];
  const Mat3 R = m.topLeftCorner<3, 3>();
  PERSEUS_CHECK((R.transpose() * R - Mat3::Identity()).norm() < 1e-4 && R.determinant() > 0,
                "{}: world_from_cam is not rigid", where);
  return SE3::FromMatrix(m);
}

}  // namespace

std::vector<KeyframeView> ReadKeyframeViews(const std::string& keyframes_dir,
                                            const std::string& masks_dir_in) {
  const std::string path = (fs::path(keyframes_dir) / "keyframes.json").string();
  CheckFileExists(path, "keyframes file");
  std::string masks_dir = masks_dir_in;
  if (masks_dir.empty()) {
    // <folder>/masks, else the run folder's masks/ beside a keyframes/ folder.
    const fs::path inside = fs::path(keyframes_dir) / "masks";
    const fs::path beside = fs::path(keyframes_dir).parent_path() / "masks";
    masks_dir = (fs::is_directory(inside) || !fs::is_directory(beside) ? inside : beside).string();
  }
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(ReadTextFile(path));
  } catch (const nlohmann::json::exception& e) {
    PERSEUS_THROW_INPUT("{}: not valid JSON ({})", path, e.what());
  }
  PERSEUS_CHECK(root.contains("keyframes") && root["keyframes"].is_array(),
                "{}: expected an array 'keyframes'", path);
  std::optional<PinholeCamera> shared_camera;
  if (root.contains("camera")) shared_camera = ReadCamera(root["camera"], path + ": camera");
  std::vector<KeyframeView> views;
  int k = 0;
  for (const auto& j : root["keyframes"]) {
    const std::string where = fmt::format("{}: keyframes[{}]", path, k++);
    PERSEUS_CHECK(j.is_object(), "{}: expected an object", where);
    const int index = static_cast<int>(j.contains("frame_index") ? Number(j, "frame_index", where)
                                                                 : Number(j, "index", where));
    const auto t_ns = j.contains("t_ns") && j["t_ns"].is_number_integer()
                          ? j["t_ns"].get<int64_t>()
                          : static_cast<int64_t>(Number(j, "t_ns", where));
    PERSEUS_CHECK(j.contains("world_from_cam"), "{}: missing 'world_from_cam'", where);
    const SE3 pose = ReadPose(j["world_from_cam"], where);
    PERSEUS_CHECK(j.contains("camera") || shared_camera,
                  "{}: no 'camera' (neither per keyframe nor for the file)", where);
    const PinholeCamera camera =
        j.contains("camera") ? ReadCamera(j["camera"], where + ": camera") : *shared_camera;
    const int w = camera.width(), h = camera.height();
    const std::string mask_path = (fs::path(masks_dir) / MaskName(index)).string();
    CheckFileExists(mask_path, fmt::format("mask of keyframe {} (frame {})", k - 1, index));
    cv::Mat mask = cv::imread(mask_path, cv::IMREAD_UNCHANGED);
    PERSEUS_CHECK(!mask.empty(), "{}: cannot be read as an image", mask_path);
    PERSEUS_CHECK(mask.type() == CV_8UC1, "{}: expected an 8-bit single-channel label map",
                  mask_path);
    PERSEUS_CHECK(mask.cols == w && mask.rows == h,
                  "{}: expected {}x{} px (the keyframe's rectified camera), found {}x{}", mask_path,
                  w, h, mask.cols, mask.rows);
    cv::Mat depth;
    if (j.contains("depth") && j["depth"].is_string()) {
      const std::string dp = (fs::path(keyframes_dir) / j["depth"].get<std::string>()).string();
      CheckFileExists(dp, fmt::format("depth of keyframe {}", index));
      depth = cv::imread(dp, cv::IMREAD_UNCHANGED);
      PERSEUS_CHECK(depth.type() == CV_32FC1 && depth.cols == w && depth.rows == h,
                    "{}: expected a {}x{} 32-bit float depth map", dp, w, h);
    } else if (j.contains("inv_depth") && j["inv_depth"].is_string()) {
      const std::string dp = (fs::path(keyframes_dir) / j["inv_depth"].get<std::string>()).string();
      CheckFileExists(dp, fmt::format("inverse depth of keyframe {}", index));
      cv::Mat inv = cv::imread(dp, cv::IMREAD_UNCHANGED);
      PERSEUS_CHECK(inv.type() == CV_32FC1, "{}: expected a 32-bit float inverse depth map", dp);
      if (inv.size() != mask.size()) cv::resize(inv, inv, mask.size(), 0, 0, cv::INTER_NEAREST);
      depth = cv::Mat(inv.size(), CV_32F, cv::Scalar(0));
      for (int v = 0; v < inv.rows; ++v)
        for (int u = 0; u < inv.cols; ++u) {
          const float x = inv.at<float>(v, u);
          if (x > 0 && std::isfinite(x)) depth.at<float>(v, u) = 1.0f / x;
        }
    }
    views.push_back(KeyframeView{t_ns, pose, camera, mask, depth});
  }
  PERSEUS_CHECK(!views.empty(), "{}: no keyframes", path);
  return views;
}

void WriteKeyframeViews(const std::string& keyframes_dir, const std::string& masks_dir,
                        const std::vector<KeyframeView>& views,
                        const std::vector<int>& frame_indices) {
  PERSEUS_REQUIRE(views.size() == frame_indices.size());
  EnsureWritableDirectory(keyframes_dir);
  EnsureWritableDirectory(masks_dir);
  nlohmann::json root;
  root["frame"] = "map";
  root["keyframes"] = nlohmann::json::array();
  for (size_t k = 0; k < views.size(); ++k) {
    const KeyframeView& v = views[k];
    nlohmann::json j;
    j["index"] = frame_indices[k];
    j["t_ns"] = v.t_ns;
    const Mat4 m = v.world_from_cam.Matrix();
    std::vector<double> flat;
    for (int i = 0; i < 16; ++i) flat.push_back(m(i / 4, i % 4));
    j["world_from_cam"] = flat;
    j["camera"] = {{"width", v.camera.width()}, {"height", v.camera.height()},
                   {"fx", v.camera.fx()},       {"fy", v.camera.fy()},
                   {"cx", v.camera.cx()},       {"cy", v.camera.cy()}};
    if (!v.depth.empty()) {
      const std::string rel = fmt::format("depth/{:06d}.tiff", frame_indices[k]);
      EnsureWritableDirectory((fs::path(keyframes_dir) / "depth").string());
      PERSEUS_CHECK(cv::imwrite((fs::path(keyframes_dir) / rel).string(), v.depth),
                    "{}: cannot write", rel);
      j["depth"] = rel;
    }
    const std::string mask_path = (fs::path(masks_dir) / MaskName(frame_indices[k])).string();
    PERSEUS_CHECK(cv::imwrite(mask_path, v.mask), "{}: cannot write", mask_path);
    root["keyframes"].push_back(j);
  }
  WriteTextFileAtomically((fs::path(keyframes_dir) / "keyframes.json").string(),
                          root.dump(2) + "\n");
}

}  // namespace perseus::eval

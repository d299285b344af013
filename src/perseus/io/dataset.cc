#include "perseus/io/dataset.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include <yaml-cpp/yaml.h>
#include <opencv2/imgcodecs.hpp>

#include "perseus/io/yaml_file.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus {
namespace fs = std::filesystem;
namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool IsImageFile(const fs::path& p) {
  static const char* kExt[] = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff"};
  const std::string ext = Lower(p.extension().string());
  return std::any_of(std::begin(kExt), std::end(kExt), [&](const char* e) { return ext == e; });
}

// Stem → path of the files of a folder (all extensions OpenCV reads).
std::map<std::string, std::string> FilesByStem(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const std::string& f : ListImages(dir)) out.emplace(fs::path(f).stem().string(), f);
  return out;
}

// meta.yaml: a few known fields; everything else is kept for the generator's own use.
DatasetMeta ReadMeta(const std::string& path) {
  DatasetMeta meta;
  const YAML::Node root = LoadYamlFile(path, "dataset description");
  if (!root.IsMap()) {
    if (root.IsNull()) return meta;
    PERSEUS_THROW_INPUT("{}: expected a YAML mapping at the top level", path);
  }
  auto number = [&](const YAML::Node& node, const std::string& field, auto* out) {
    if (!node || node.IsNull()) return;
    try {
      *out = node.as<std::decay_t<decltype(*out)>>();
    } catch (const YAML::Exception&) {
      PERSEUS_THROW_INPUT("{}: field '{}' must be a number, found '{}'", path, field,
                          node.IsScalar() ? node.Scalar() : std::string("a non-scalar"));
    }
  };
  number(root["fps"], "fps", &meta.fps);
  number(root["image_width"], "image_width", &meta.image_width);
  number(root["image_height"], "image_height", &meta.image_height);
  number(root["depth_scale_mm"], "depth_scale_mm", &meta.depth_scale_mm);
  PERSEUS_CHECK(meta.depth_scale_mm > 0, "{}: field 'depth_scale_mm' must be positive, found {}",
                path, meta.depth_scale_mm);
  if (const YAML::Node b = root["calibration_board"]; b && b.IsMap()) {
    number(b["inner_corners_cols"], "calibration_board.inner_corners_cols", &meta.board_cols);
    number(b["inner_corners_rows"], "calibration_board.inner_corners_rows", &meta.board_rows);
    number(b["square_mm"], "calibration_board.square_mm", &meta.board_square_mm);
  }
  if (const YAML::Node r = root["rendering"]; r && r.IsMap()) {
    number(r["aperture_radius_px"], "rendering.aperture_radius_px", &meta.aperture_radius_px);
  }
  number(root["aperture_radius_px"], "aperture_radius_px", &meta.aperture_radius_px);
  return meta;
}

}  // namespace

std::vector<std::string> ListImages(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) PERSEUS_THROW_INPUT("{}: is not a folder", dir);
  std::vector<std::string> files;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file() && IsImageFile(e.path()) && e.path().filename().string()[0] != '.') {
      files.push_back(e.path().string());
    }
  }
  std::sort(files.begin(), files.end(), [](const std::string& a, const std::string& b) {
    return NaturalLess(fs::path(a).filename().string(), fs::path(b).filename().string());
  });
  return files;
}

std::vector<int64_t> ReadTimestamps(const std::string& path) {
  std::istringstream in(ReadTextFile(path));
  std::vector<int64_t> t;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    std::istringstream ls(line.substr(start));
    std::string tok;
    ls >> tok;
    int64_t value = 0;
    try {
      size_t used = 0;
      if (tok.find_first_of(".eE") != std::string::npos) {
        const double s = std::stod(tok, &used);
        PERSEUS_CHECK(std::isfinite(s), "{}: line {}: time is not finite", path, line_no);
        value = static_cast<int64_t>(std::llround(s * 1e9));
      } else {
        value = std::stoll(tok, &used);
      }
      if (used != tok.size()) throw std::invalid_argument(tok);
    } catch (const std::logic_error&) {
      PERSEUS_THROW_INPUT("{}: line {}: expected a time (integer t_ns, or seconds), found '{}'",
                          path, line_no, tok);
    }
    if (!t.empty() && value <= t.back()) {
      PERSEUS_THROW_INPUT("{}: line {}: times must increase, found {} after {}", path, line_no,
                          value, t.back());
    }
    t.push_back(value);
  }
  return t;
}

void WriteTimestamps(const std::string& path, const std::vector<int64_t>& t_ns) {
  std::string text;
  for (int64_t t : t_ns) text += std::to_string(t) + "\n";
  WriteTextFileAtomically(path, text);
}

bool Dataset::IsDataset(const std::string& dir) {
  std::error_code ec;
  const fs::path d(dir);
  const bool described = fs::exists(d / "meta.yaml", ec) || fs::exists(d / "timestamps.txt", ec);
  const bool frames = fs::is_directory(d / "rgb", ec) || fs::exists(d / "video.mp4", ec);
  return described && frames;
}

Dataset Dataset::Open(const std::string& dir) {
  std::error_code ec;
  PERSEUS_CHECK(fs::is_directory(dir, ec), "dataset: {} is not a folder", dir);
  Dataset ds;
  ds.dir_ = dir;
  if (ds.Has("meta.yaml")) ds.meta_ = ReadMeta(ds.Path("meta.yaml"));
  if (fs::is_directory(ds.Path("rgb"), ec)) {
    ds.rgb_files_ = ListImages(ds.Path("rgb"));
    PERSEUS_CHECK(!ds.rgb_files_.empty(), "{}: no images (png, jpg, bmp, tif) found",
                  ds.Path("rgb"));
  }
  if (ds.Has("video.mp4")) ds.video_path_ = ds.Path("video.mp4");
  PERSEUS_CHECK(!ds.rgb_files_.empty() || ds.has_video(),
                "dataset {}: expected rgb/ with images or video.mp4, found neither", dir);
  if (ds.Has("timestamps.txt")) {
    ds.timestamps_ = ReadTimestamps(ds.Path("timestamps.txt"));
    if (!ds.rgb_files_.empty() && ds.timestamps_.size() != ds.rgb_files_.size()) {
      PERSEUS_THROW_INPUT("{}: {} timestamps but {} images in rgb/", ds.Path("timestamps.txt"),
                          ds.timestamps_.size(), ds.rgb_files_.size());
    }
  }
  // Depth and masks, aligned with the frames by file stem (rgb/) or by order (video).
  for (auto [sub, out] : {std::pair{"depth", &ds.depth_files_}, {"mask", &ds.mask_files_}}) {
    if (!fs::is_directory(ds.Path(sub), ec)) continue;
    if (!ds.rgb_files_.empty()) {
      const std::map<std::string, std::string> by_stem = FilesByStem(ds.Path(sub));
      if (by_stem.empty()) continue;
      for (const std::string& f : ds.rgb_files_) {
        const auto it = by_stem.find(fs::path(f).stem().string());
        out->push_back(it == by_stem.end() ? std::string() : it->second);
      }
    } else {
      *out = ListImages(ds.Path(sub));
    }
  }
  return ds;
}

std::string Dataset::Path(const std::string& relative) const {
  return (fs::path(dir_) / relative).string();
}

bool Dataset::Has(const std::string& relative) const {
  std::error_code ec;
  return fs::exists(Path(relative), ec);
}

std::string Dataset::DepthFile(int64_t index) const {
  if (index < 0 || index >= static_cast<int64_t>(depth_files_.size())) return {};
  return depth_files_[index];
}

std::string Dataset::MaskFile(int64_t index) const {
  if (index < 0 || index >= static_cast<int64_t>(mask_files_.size())) return {};
  return mask_files_[index];
}

cv::Mat Dataset::ReadDepth(int64_t index) const {
  const std::string f = DepthFile(index);
  if (f.empty()) return {};
  const cv::Mat raw = cv::imread(f, cv::IMREAD_UNCHANGED);
  PERSEUS_CHECK(!raw.empty(), "{}: cannot be read as a depth image", f);
  PERSEUS_CHECK(raw.channels() == 1, "{}: depth must have one channel, found {}", f,
                raw.channels());
  cv::Mat depth;
  if (raw.depth() == CV_32F) {
    depth = raw;
  } else if (raw.depth() == CV_16U) {
    raw.convertTo(depth, CV_32F, meta_.depth_scale_mm);
  } else if (raw.depth() == CV_64F) {
    raw.convertTo(depth, CV_32F);
  } else {
    PERSEUS_THROW_INPUT("{}: depth must be float32 (mm) or uint16 (times depth_scale_mm)", f);
  }
  return depth;
}

cv::Mat Dataset::ReadMask(int64_t index) const {
  const std::string f = MaskFile(index);
  if (f.empty()) return {};
  const cv::Mat m = cv::imread(f, cv::IMREAD_UNCHANGED);
  PERSEUS_CHECK(!m.empty(), "{}: cannot be read as a label image", f);
  PERSEUS_CHECK(m.type() == CV_8U, "{}: labels must be 8-bit with one channel", f);
  return m;
}

std::vector<std::string> Dataset::CalibImages() const {
  std::error_code ec;
  if (!fs::is_directory(calib_dir(), ec)) return {};
  return ListImages(calib_dir());
}

}  // namespace perseus

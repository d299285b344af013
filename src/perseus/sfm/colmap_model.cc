#include "perseus/sfm/colmap_model.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus::sfm {

namespace {

// The lines of a text file with their 1-based numbers; comment lines are dropped, empty lines
// kept (an image without observations has an empty second line in images.txt).
struct Line {
  int number = 0;
  std::string text;
};

std::vector<Line> ReadLines(const std::string& path) {
  CheckFileExists(path, "COLMAP model");
  std::ifstream in(path);
  PERSEUS_CHECK(in.good(), "{}: cannot be read", path);
  std::vector<Line> lines;
  std::string s;
  int n = 0;
  while (std::getline(in, s)) {
    ++n;
    if (!s.empty() && s.back() == '\r') s.pop_back();
    if (!s.empty() && s[0] == '#') continue;
    lines.push_back({n, s});
  }
  return lines;
}

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream ss(s);
  std::string tok;
  while (ss >> tok) out.push_back(tok);
  return out;
}

bool IsBlank(const std::string& s) { return s.find_first_not_of(" \t") == std::string::npos; }

// Strict number parsing: the whole token must be a finite number.
double ToDouble(const std::string& tok, const std::string& path, int line, const char* what) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(tok.c_str(), &end);
  PERSEUS_CHECK(end != tok.c_str() && *end == '\0' && errno == 0 && std::isfinite(v),
                "{}: line {}: {} is not a number: '{}'", path, line, what, tok);
  return v;
}

int64_t ToInt(const std::string& tok, const std::string& path, int line, const char* what) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(tok.c_str(), &end, 10);
  PERSEUS_CHECK(end != tok.c_str() && *end == '\0' && errno == 0,
                "{}: line {}: {} is not an integer: '{}'", path, line, what, tok);
  return v;
}

}  // namespace

std::map<int64_t, ColmapCamera> ReadColmapCameras(const std::string& path) {
  std::map<int64_t, ColmapCamera> cameras;
  for (const Line& l : ReadLines(path)) {
    if (IsBlank(l.text)) continue;
    const auto f = Split(l.text);
    PERSEUS_CHECK(f.size() >= 4,
                  "{}: line {}: expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS..., found {} fields",
                  path, l.number, f.size());
    ColmapCamera c;
    c.id = ToInt(f[0], path, l.number, "CAMERA_ID");
    c.model = f[1];
    c.width = static_cast<int>(ToInt(f[2], path, l.number, "WIDTH"));
    c.height = static_cast<int>(ToInt(f[3], path, l.number, "HEIGHT"));
    PERSEUS_CHECK(c.width > 0 && c.height > 0, "{}: line {}: camera size {}x{} is not positive",
                  path, l.number, c.width, c.height);
    for (size_t k = 4; k < f.size(); ++k)
      c.params.push_back(ToDouble(f[k], path, l.number, "PARAM"));
    PERSEUS_CHECK(c.model != "PINHOLE" || c.params.size() == 4,
                  "{}: line {}: a PINHOLE camera has 4 parameters (fx fy cx cy), found {}", path,
                  l.number, c.params.size());
    PERSEUS_CHECK(cameras.emplace(c.id, c).second, "{}: line {}: camera {} is listed twice", path,
                  l.number, c.id);
  }
  return cameras;
}

std::map<int64_t, ColmapImage> ReadColmapImages(const std::string& path) {
  const std::vector<Line> lines = ReadLines(path);
  std::map<int64_t, ColmapImage> images;
  size_t i = 0;
  while (i < lines.size()) {
    // Blank lines between records (e.g. at the end of the file) are not image headers.
    if (IsBlank(lines[i].text)) {
      ++i;
      continue;
    }
    const Line& head = lines[i];
    const auto f = Split(head.text);
    PERSEUS_CHECK(f.size() >= 10,
                  "{}: line {}: expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME, found {} "
                  "fields",
                  path, head.number, f.size());
    ColmapImage im;
    im.id = ToInt(f[0], path, head.number, "IMAGE_ID");
    const Eigen::Quaterniond q(
        ToDouble(f[1], path, head.number, "QW"), ToDouble(f[2], path, head.number, "QX"),
        ToDouble(f[3], path, head.number, "QY"), ToDouble(f[4], path, head.number, "QZ"));
    PERSEUS_CHECK(std::abs(q.norm() - 1.0) < 1e-3,
                  "{}: line {}: the quaternion of image {} is not a unit quaternion (norm {})",
                  path, head.number, im.id, q.norm());
    const Vec3 t(ToDouble(f[5], path, head.number, "TX"), ToDouble(f[6], path, head.number, "TY"),
                 ToDouble(f[7], path, head.number, "TZ"));
    im.cam_from_world = SE3(q, t);
    im.camera_id = ToInt(f[8], path, head.number, "CAMERA_ID");
    // The name is the rest of the line (it may contain spaces).
    std::istringstream ss(head.text);
    std::string skip;
    for (int k = 0; k < 9; ++k) ss >> skip;
    std::getline(ss >> std::ws, im.name);
    PERSEUS_CHECK(i + 1 < lines.size(),
                  "{}: line {}: image {} has no line of 2D points after it (each image takes two "
                  "lines)",
                  path, head.number, im.id);
    const Line& pts = lines[i + 1];
    const auto g = Split(pts.text);
    PERSEUS_CHECK(g.size() % 3 == 0,
                  "{}: line {}: the 2D points of image {} are not triples X Y POINT3D_ID ({} "
                  "fields)",
                  path, pts.number, im.id, g.size());
    im.points2d.reserve(g.size() / 3);
    for (size_t k = 0; k < g.size(); k += 3) {
      im.points2d.push_back({ToDouble(g[k], path, pts.number, "X"),
                             ToDouble(g[k + 1], path, pts.number, "Y"),
                             ToInt(g[k + 2], path, pts.number, "POINT3D_ID")});
    }
    PERSEUS_CHECK(images.emplace(im.id, std::move(im)).second,
                  "{}: line {}: image {} is listed twice", path, head.number,
                  ToInt(f[0], path, head.number, "IMAGE_ID"));
    i += 2;
  }
  return images;
}

std::map<int64_t, ColmapPoint> ReadColmapPoints(const std::string& path) {
  std::map<int64_t, ColmapPoint> points;
  for (const Line& l : ReadLines(path)) {
    if (IsBlank(l.text)) continue;
    const auto f = Split(l.text);
    PERSEUS_CHECK(f.size() >= 8 && f.size() % 2 == 0,
                  "{}: line {}: expected POINT3D_ID X Y Z R G B ERROR and (IMAGE_ID, "
                  "POINT2D_IDX) pairs, found {} fields",
                  path, l.number, f.size());
    ColmapPoint p;
    p.id = ToInt(f[0], path, l.number, "POINT3D_ID");
    p.xyz = Vec3(ToDouble(f[1], path, l.number, "X"), ToDouble(f[2], path, l.number, "Y"),
                 ToDouble(f[3], path, l.number, "Z"));
    for (int c = 0; c < 3; ++c) {
      const int64_t v = ToInt(f[4 + c], path, l.number, "R/G/B");
      PERSEUS_CHECK(v >= 0 && v <= 255, "{}: line {}: colour component {} is not in 0..255", path,
                    l.number, v);
      p.color[c] = static_cast<uint8_t>(v);
    }
    p.error = ToDouble(f[7], path, l.number, "ERROR");
    for (size_t k = 8; k < f.size(); k += 2) {
      p.track.push_back({ToInt(f[k], path, l.number, "IMAGE_ID"),
                         ToInt(f[k + 1], path, l.number, "POINT2D_IDX")});
    }
    PERSEUS_CHECK(points.emplace(p.id, p).second, "{}: line {}: point {} is listed twice", path,
                  l.number, p.id);
  }
  return points;
}

ColmapModel ReadColmapTextModel(const std::string& dir) {
  ColmapModel m;
  m.cameras = ReadColmapCameras(dir + "/cameras.txt");
  m.images = ReadColmapImages(dir + "/images.txt");
  m.points = ReadColmapPoints(dir + "/points3D.txt");
  for (const auto& [id, im] : m.images) {
    PERSEUS_CHECK(m.cameras.count(im.camera_id),
                  "{}/images.txt: image {} uses camera {}, which "
                  "cameras.txt does not list",
                  dir, id, im.camera_id);
  }
  for (const auto& [id, p] : m.points) {
    for (const auto& t : p.track) {
      auto it = m.images.find(t.image_id);
      PERSEUS_CHECK(it != m.images.end(),
                    "{}/points3D.txt: point {} is observed in image {}, which images.txt does not "
                    "list",
                    dir, id, t.image_id);
      PERSEUS_CHECK(
          t.point2d_idx >= 0 && t.point2d_idx < static_cast<int64_t>(it->second.points2d.size()),
          "{}/points3D.txt: point {} refers to observation {} of image {}, which has {}", dir, id,
          t.point2d_idx, t.image_id, it->second.points2d.size());
    }
  }
  return m;
}

}  // namespace perseus::sfm

#include "perseus/io/point_cloud_io.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus {

void PointCloud::Reserve(size_t n) {
  points.reserve(n);
  colors.reserve(n);
  labels.reserve(n);
}

void PointCloud::CheckConsistent() const {
  const size_t n = points.size();
  auto ok = [n](size_t m) { return m == 0 || m == n; };
  PERSEUS_REQUIRE(ok(colors.size()) && ok(labels.size()) && ok(confidences.size()) &&
                      ok(keyframes.size()) && ok(pixels.size()) && ok(normals.size()),
                  "point cloud attributes must be empty or have one entry per point ({})", n);
}

void PointCloud::Append(const PointCloud& other) {
  const bool was_empty = empty();
  auto append = [&](auto& mine, const auto& theirs, const char* name) {
    PERSEUS_REQUIRE(was_empty || mine.empty() == theirs.empty() || other.empty(),
                    "appending clouds with different attributes ({})", name);
    mine.insert(mine.end(), theirs.begin(), theirs.end());
  };
  append(colors, other.colors, "colors");
  append(labels, other.labels, "labels");
  append(confidences, other.confidences, "confidences");
  append(keyframes, other.keyframes, "keyframes");
  append(pixels, other.pixels, "pixels");
  append(normals, other.normals, "normals");
  points.insert(points.end(), other.points.begin(), other.points.end());
}

void WritePly(const std::string& path, const PointCloud& cloud) {
  cloud.CheckConsistent();
  const size_t n = cloud.size();
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment PERSEUS point cloud, units: mm\n"
         << "element vertex " << n << "\n"
         << "property float x\nproperty float y\nproperty float z\n";
  const bool has_color = !cloud.colors.empty(), has_label = !cloud.labels.empty();
  const bool has_conf = !cloud.confidences.empty(), has_kf = !cloud.keyframes.empty();
  const bool has_normal = !cloud.normals.empty(), has_px = !cloud.pixels.empty();
  if (has_normal) header << "property float nx\nproperty float ny\nproperty float nz\n";
  if (has_color) header << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (has_label) header << "property uchar label\n";
  if (has_conf) header << "property float confidence\n";
  if (has_kf) header << "property uint keyframe\n";
  if (has_px) header << "property uint pixel\n";
  header << "end_header\n";

  const size_t stride = 12 + (has_normal ? 12 : 0) + (has_color ? 3 : 0) + (has_label ? 1 : 0) +
                        (has_conf ? 4 : 0) + (has_kf ? 4 : 0) + (has_px ? 4 : 0);
  std::vector<char> data(stride * n);
  // x86 and ARM Linux are little-endian, as the header says.
  for (size_t i = 0; i < n; ++i) {
    char* p = data.data() + i * stride;
    std::memcpy(p, cloud.points[i].data(), 12);
    p += 12;
    if (has_normal) {
      std::memcpy(p, cloud.normals[i].data(), 12);
      p += 12;
    }
    if (has_color) {
      std::memcpy(p, cloud.colors[i].data(), 3);
      p += 3;
    }
    if (has_label) *p++ = static_cast<char>(cloud.labels[i]);
    if (has_conf) {
      std::memcpy(p, &cloud.confidences[i], 4);
      p += 4;
    }
    if (has_kf) {
      std::memcpy(p, &cloud.keyframes[i], 4);
      p += 4;
    }
    if (has_px) std::memcpy(p, &cloud.pixels[i], 4);
  }
  WriteFileAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    PERSEUS_CHECK(out.good(), "{}: cannot open for writing", path);
    const std::string h = header.str();
    out.write(h.data(), static_cast<std::streamsize>(h.size()));
    out.write(data.data(), static_cast<std::streamsize>(data.size()));
    out.close();
    PERSEUS_CHECK(!out.fail(), "{}: write failed (disk full?)", path);
  });
}

namespace {

enum class PlyType { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kFloat32, kFloat64 };

bool ParseType(const std::string& name, PlyType* type, int* size) {
  static const struct {
    const char* a;
    const char* b;
    PlyType t;
    int s;
  } kTypes[] = {
      {"char", "int8", PlyType::kInt8, 1},        {"uchar", "uint8", PlyType::kUInt8, 1},
      {"short", "int16", PlyType::kInt16, 2},     {"ushort", "uint16", PlyType::kUInt16, 2},
      {"int", "int32", PlyType::kInt32, 4},       {"uint", "uint32", PlyType::kUInt32, 4},
      {"float", "float32", PlyType::kFloat32, 4}, {"double", "float64", PlyType::kFloat64, 8}};
  for (const auto& t : kTypes) {
    if (name == t.a || name == t.b) {
      *type = t.t;
      *size = t.s;
      return true;
    }
  }
  return false;
}

struct Property {
  std::string name;
  PlyType type;
  int size;
  bool is_list = false;
};

struct Element {
  std::string name;
  size_t count = 0;
  std::vector<Property> properties;
};

double ReadBinary(const char* p, PlyType type, bool swap) {
  char buf[8];
  int size = 0;
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUInt8:
      size = 1;
      break;
    case PlyType::kInt16:
    case PlyType::kUInt16:
      size = 2;
      break;
    case PlyType::kInt32:
    case PlyType::kUInt32:
    case PlyType::kFloat32:
      size = 4;
      break;
    case PlyType::kFloat64:
      size = 8;
      break;
  }
  std::memcpy(buf, p, size);
  if (swap) std::reverse(buf, buf + size);
  switch (type) {
    case PlyType::kInt8:
      return static_cast<int8_t>(buf[0]);
    case PlyType::kUInt8:
      return static_cast<uint8_t>(buf[0]);
    case PlyType::kInt16: {
      int16_t v;
      std::memcpy(&v, buf, 2);
      return v;
    }
    case PlyType::kUInt16: {
      uint16_t v;
      std::memcpy(&v, buf, 2);
      return v;
    }
    case PlyType::kInt32: {
      int32_t v;
      std::memcpy(&v, buf, 4);
      return v;
    }
    case PlyType::kUInt32: {
      uint32_t v;
      std::memcpy(&v, buf, 4);
      return v;
    }
    case PlyType::kFloat32: {
      float v;
      std::memcpy(&v, buf, 4);
      return v;
    }
    case PlyType::kFloat64: {
      double v;
      std::memcpy(&v, buf, 8);
      return v;
    }
  }
  return 0;
}

}  // namespace

PointCloud ReadPly(const std::string& path) {
  CheckFileExists(path, "point cloud");
  std::ifstream in(path, std::ios::binary);
  PERSEUS_CHECK(in.good(), "{}: cannot be opened", path);
  std::string line;
  std::getline(in, line);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  PERSEUS_CHECK(line == "ply", "{}: not a PLY file (first line is not 'ply')", path);

  std::string format;
  std::vector<Element> elements;
  bool ended = false;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "format") {
      ls >> format;
    } else if (key == "element") {
      Element e;
      long long count = -1;
      ls >> e.name >> count;
      PERSEUS_CHECK(!ls.fail() && count >= 0, "{}: header line {}: bad element '{}'", path, line_no,
                    line);
      e.count = static_cast<size_t>(count);
      elements.push_back(e);
    } else if (key == "property") {
      PERSEUS_CHECK(!elements.empty(), "{}: header line {}: property before any element", path,
                    line_no);
      Property p;
      std::string type;
      ls >> type;
      if (type == "list") {
        std::string count_type, item_type;
        ls >> count_type >> item_type >> p.name;
        p.is_list = true;
        PERSEUS_CHECK(ParseType(count_type, &p.type, &p.size),
                      "{}: header line {}: unknown type '{}'", path, line_no, count_type);
      } else {
        ls >> p.name;
        PERSEUS_CHECK(ParseType(type, &p.type, &p.size), "{}: header line {}: unknown type '{}'",
                      path, line_no, type);
      }
      elements.back().properties.push_back(p);
    } else if (key == "end_header") {
      ended = true;
      break;
    } else if (key != "comment" && key != "obj_info" && !key.empty()) {
      PERSEUS_THROW_INPUT("{}: header line {}: unexpected '{}'", path, line_no, key);
    }
  }
  PERSEUS_CHECK(ended, "{}: header has no end_header line", path);
  const bool ascii = format == "ascii";
  const bool big = format == "binary_big_endian";
  PERSEUS_CHECK(ascii || big || format == "binary_little_endian",
                "{}: format: expected ascii, binary_little_endian or binary_big_endian, found '{}'",
                path, format);

  size_t vertex_index = elements.size();
  for (size_t i = 0; i < elements.size(); ++i) {
    if (elements[i].name == "vertex") vertex_index = i;
  }
  PERSEUS_CHECK(vertex_index < elements.size(), "{}: no 'vertex' element", path);
  // Elements before the vertices must be skippable: fixed-size properties only.
  size_t skip_bytes = 0;
  for (size_t i = 0; i < vertex_index; ++i) {
    for (const auto& p : elements[i].properties) {
      PERSEUS_CHECK(!p.is_list,
                    "{}: element '{}' with list properties before 'vertex' is not "
                    "supported",
                    path, elements[i].name);
      skip_bytes += p.size * elements[i].count;
    }
  }
  const Element& v = elements[vertex_index];
  int ix = -1, iy = -1, iz = -1, inx = -1, iny = -1, inz = -1, ir = -1, ig = -1, ib = -1;
  int il = -1, ic = -1, ik = -1, ipx = -1;
  size_t stride = 0;
  std::vector<size_t> offsets;
  for (size_t k = 0; k < v.properties.size(); ++k) {
    const Property& p = v.properties[k];
    PERSEUS_CHECK(!p.is_list, "{}: vertex property '{}' is a list", path, p.name);
    offsets.push_back(stride);
    stride += p.size;
    const int kk = static_cast<int>(k);
    if (p.name == "x")
      ix = kk;
    else if (p.name == "y")
      iy = kk;
    else if (p.name == "z")
      iz = kk;
    else if (p.name == "nx")
      inx = kk;
    else if (p.name == "ny")
      iny = kk;
    else if (p.name == "nz")
      inz = kk;
    else if (p.name == "red" || p.name == "r")
      ir = kk;
    else if (p.name == "green" || p.name == "g")
      ig = kk;
    else if (p.name == "blue" || p.name == "b")
      ib = kk;
    else if (p.name == "label")
      il = kk;
    else if (p.name == "confidence")
      ic = kk;
    else if (p.name == "keyframe")
      ik = kk;
    else if (p.name == "pixel")
      ipx = kk;
  }
  PERSEUS_CHECK(ix >= 0 && iy >= 0 && iz >= 0, "{}: vertex element lacks x, y or z", path);
  const bool has_normal = inx >= 0 && iny >= 0 && inz >= 0;
  const bool has_color = ir >= 0 && ig >= 0 && ib >= 0;

  PointCloud cloud;
  const size_t n = v.count;
  cloud.points.resize(n);
  if (has_normal) cloud.normals.resize(n);
  if (has_color) cloud.colors.resize(n);
  if (il >= 0) cloud.labels.resize(n);
  if (ic >= 0) cloud.confidences.resize(n);
  if (ik >= 0) cloud.keyframes.resize(n);
  if (ipx >= 0) cloud.pixels.resize(n);

  std::vector<double> values(v.properties.size());
  auto store = [&](size_t i) {
    cloud.points[i] = Eigen::Vector3f(values[ix], values[iy], values[iz]);
    if (!cloud.points[i].allFinite()) {
      PERSEUS_THROW_INPUT("{}: vertex {} has a non-finite coordinate", path, i);
    }
    if (has_normal) cloud.normals[i] = Eigen::Vector3f(values[inx], values[iny], values[inz]);
    if (has_color) {
      cloud.colors[i] = Color8(static_cast<uint8_t>(values[ir]), static_cast<uint8_t>(values[ig]),
                               static_cast<uint8_t>(values[ib]));
    }
    if (il >= 0) cloud.labels[i] = static_cast<uint8_t>(values[il]);
    if (ic >= 0) cloud.confidences[i] = static_cast<float>(values[ic]);
    if (ik >= 0) cloud.keyframes[i] = static_cast<uint32_t>(values[ik]);
    if (ipx >= 0) cloud.pixels[i] = static_cast<uint32_t>(values[ipx]);
  };

  if (ascii) {
    // Skip the lines of elements before the vertices.
    for (size_t i = 0; i < vertex_index; ++i) {
      for (size_t k = 0; k < elements[i].count; ++k) std::getline(in, line);
    }
    for (size_t i = 0; i < n; ++i) {
      PERSEUS_CHECK(static_cast<bool>(std::getline(in, line)),
                    "{}: truncated: expected {} vertices, the file ends after {}", path, n, i);
      std::istringstream ls(line);
      for (auto& val : values) {
        std::string token;
        ls >> token;
        char* end = nullptr;
        val = std::strtod(token.c_str(), &end);
        PERSEUS_CHECK(!token.empty() && end != nullptr && *end == '\0',
                      "{}: vertex {}: expected {} numbers in '{}'", path, i, values.size(), line);
      }
      store(i);
    }
    return cloud;
  }

  in.seekg(static_cast<std::streamoff>(skip_bytes), std::ios::cur);
  std::vector<char> data(stride * n);
  in.read(data.data(), static_cast<std::streamsize>(data.size()));
  const size_t got = static_cast<size_t>(in.gcount());
  PERSEUS_CHECK(got == data.size(), "{}: truncated: expected {} vertices, the file ends after {}",
                path, n, stride > 0 ? got / stride : 0);
  for (size_t i = 0; i < n; ++i) {
    const char* p = data.data() + i * stride;
    for (size_t k = 0; k < values.size(); ++k) {
      values[k] = ReadBinary(p + offsets[k], v.properties[k].type, big);
    }
    store(i);
  }
  return cloud;
}

}  // namespace perseus

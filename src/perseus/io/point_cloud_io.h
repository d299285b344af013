// Point clouds and their PLY files (DESIGN §4): binary little-endian PLY with `x y z` float32
// (mm), `red green blue` uint8, `label` uint8, optional `confidence` float32, `keyframe` uint32,
// `pixel` uint32 (v * width + u in that keyframe) and `nx ny nz` float32 — opens in CloudCompare,
// MeshLab and Open3D.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace perseus {

using Color8 = Eigen::Matrix<uint8_t, 3, 1>;  // RGB

// A point cloud as parallel arrays; an optional attribute is either empty or has one entry per
// point.
struct PointCloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<Color8> colors;
  std::vector<uint8_t> labels;
  std::vector<float> confidences;
  std::vector<uint32_t> keyframes;
  std::vector<uint32_t> pixels;  // linear pixel index v * width + u in its keyframe
  std::vector<Eigen::Vector3f> normals;

  size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  void Reserve(size_t n);
  // Appends the points of `other`; both must carry the same attributes (or this one is empty).
  void Append(const PointCloud& other);
  // Throws PreconditionError if an attribute array has the wrong length.
  void CheckConsistent() const;
};

// Writes atomically; throws InputError if the path cannot be written.
void WritePly(const std::string& path, const PointCloud& cloud);

// Reads the `vertex` element of a PLY file (binary little/big endian or ascii). Unknown vertex
// properties are skipped. Throws InputError naming the file and what is wrong for a missing or
// corrupt file: bad header, missing x/y/z, truncated data, non-finite coordinates.
PointCloud ReadPly(const std::string& path);

}  // namespace perseus

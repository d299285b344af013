// Placing a reconstruction in the CT frame: a known similarity from a registration file, or ICP
// with scale from a rough initial alignment (registration/icp.h), or none.
//
// Registration YAML (OpenCV FileStorage, DESIGN §4), any one of:
//   ct_from_slam: !!opencv-matrix 4x4      # [sR t; 0 0 0 1], the scale inside the matrix
//   ct_from_slam: { scale: s, R: !!opencv-matrix 3x3, t: !!opencv-matrix 3x1 }
//   base_from_ct: [[r00, r01, r02, t0], ..., [0, 0, 0, 1]]   # a plain list of rows (meta.yaml)
// The field name defaults to the first present of ct_from_slam, base_from_slam, ct_from_map;
// other fields (rmse, inliers, time offset) are ignored. A 4×4 matrix is split into s = det(A)^⅓
// and R = A / s, which must be a rotation (|RᵀR − I| < 1e-4). A top-level `scale` that
// disagrees with that matrix is an error (it would mean a rigid matrix plus a separate scale).
#pragma once

#include <string>

#include "perseus/geometry/sim3.h"
#include "perseus/io/point_cloud_io.h"

namespace perseus::eval {

// Throws InputError naming the file and field. A field named the other way round (e.g. the
// simulator's base_from_ct for a map in the robot base frame) is inverted with `invert`.
Sim3 ReadSimilarityYaml(const std::string& path, const std::string& field = "",
                        bool invert = false);

// Whether the YAML file has a field `name` (false for a missing or unreadable file).
bool YamlHasField(const std::string& path, const std::string& name);

// A similarity from a 4×4 matrix; `where` names it in errors.
Sim3 SimilarityFromMatrix(const Eigen::Matrix4d& m, const std::string& where);

// Points mapped by T; normals rotated (the scale does not change directions).
PointCloud TransformCloud(const Sim3& T, const PointCloud& cloud);

}  // namespace perseus::eval

// Transforms in YAML (OpenCV FileStorage): a 4×4 matrix field named by its frames
// (`ee_from_cam`, `base_from_ct`, ...) plus optional scalar fields (residuals, scale, RMSE).
// Used for the hand-eye calibration and registration files (DESIGN §4).
#pragma once

#include <map>
#include <string>

#include <Eigen/Core>

#include "perseus/geometry/se3.h"

namespace perseus {

void WriteTransformYaml(const std::string& path, const std::string& name, const Eigen::Matrix4d& m,
                        const std::map<std::string, double>& extra = {});

// Reads the 4×4 matrix `name`; throws InputError naming the file and field.
Eigen::Matrix4d ReadTransformYaml(const std::string& path, const std::string& name);

// Reads `name` and checks that it is rigid (orthonormal rotation with det +1 within 1e-4,
// last row 0 0 0 1).
SE3 ReadRigidTransformYaml(const std::string& path, const std::string& name);

// Reads an optional scalar field; returns `fallback` when absent.
double ReadYamlScalar(const std::string& path, const std::string& name, double fallback);

}  // namespace perseus

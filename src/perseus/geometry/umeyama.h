// Least-squares similarity (or rigid) alignment of corresponding point sets (Umeyama 1991),
// through Eigen's implementation, with input validation and the residuals a user wants.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "perseus/geometry/sim3.h"

namespace perseus {

struct AlignmentResult {
  Sim3 dst_from_src;  // scale is 1 when estimated without scale
  double rmse = 0.0;  // root mean square of |dst - T src|, in dst units
  double max_error = 0.0;
  int num_points = 0;
};

// Aligns src onto dst (dst ≈ T * src). Needs at least 3 corresponding, non-collinear points;
// throws InputError otherwise, or when sizes differ or a point is not finite.
AlignmentResult AlignUmeyama(const std::vector<Vec3>& src, const std::vector<Vec3>& dst,
                             bool with_scale);

}  // namespace perseus

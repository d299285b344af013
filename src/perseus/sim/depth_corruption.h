// A depth map made worse on purpose, for testing RGB-D mode without a depth sensor or a learned
// model (the simulator's ground truth as the prior): a global scale error, a smooth relative
// noise field (the low-frequency, per-frame error of a learned model or of a sensor's
// calibration), and missing regions in blobs (a sensor's dropouts on specular or out-of-range
// tissue). `perseus run --prior-noise / --prior-scale / --prior-holes` apply it to every prior.
#pragma once

#include <opencv2/core.hpp>

#include "perseus/util/random.h"

namespace perseus::sim {

struct DepthCorruption {
  double noise = 0.0;  // standard deviation of the relative noise field (0.05 = 5%)
  double scale = 1.0;  // global scale error (1.03 = 3% too deep)
  double holes = 0.0;  // share of the valid pixels set missing (0), in blobs; below 1
  // The noise field: Gaussian values on a noise_cells² grid, bicubic-upsampled; the holes: where
  // a hole_cells² field of the same kind is below its `holes` quantile.
  int noise_cells = 8;
  int hole_cells = 12;
  bool Check() const {
    return noise >= 0 && scale > 0 && holes >= 0 && holes < 1 && noise_cells >= 2 &&
           hole_cells >= 2;
  }
  bool Any() const { return noise > 0 || scale != 1.0 || holes > 0; }
};

// depth · scale · (1 + noise field), and 0 in the holes; pixels ≤ 0 (missing) stay 0. CV_32F in
// and out. Deterministic for a given `rng` state.
cv::Mat CorruptDepth(const cv::Mat& depth_mm, const DepthCorruption& c, Rng& rng);

}  // namespace perseus::sim

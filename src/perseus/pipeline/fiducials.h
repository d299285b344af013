// Scale accuracy against fiducials (DESIGN §8): pairs of marks on the tissue whose true distance
// is known (cauterised marks measured with calipers; the simulator's fiducials.csv gives them
// in the CT frame with their distances).
//
// Each mark is located in the reconstruction the way a user would: where it appears in a
// keyframe image, the reconstructed depth of that pixel is back-projected with the keyframe's
// estimated pose. The ground-truth pose is used only to know at which pixel the mark appears
// (a user clicks it); the 3D position, and so the measured distance, is the system's own. A mark
// seen in several keyframes is averaged, the closer views weighing more (1 / depth²). The ratio
// estimated / true distance is the scale accuracy (100% = exact).
//
// Two figures say how far to trust it. With a handful of pairs the mean ratio has a sampling
// error of its own: the standard error over the pairs. And the same marks located once more with
// their true depth at their pixels (the z of the CT point in the true camera, mm) but the run's
// poses separate the depth's share of the error from the poses' (the distance between two marks
// that one view sees comes from its depth; the poses, and through them the registration, enter
// where a mark's views are averaged and where its two ends come from different views). It means
// what it says for a map in millimetres (a registered or RGB-D run's).
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "perseus/geometry/trajectory.h"

namespace perseus::pipeline {

struct Fiducial {
  int id = 0;
  Vec3 a_ct, b_ct;  // the two marks, CT frame (mm)
  double distance_mm = 0;
};

// Reads fiducials.csv (header id,x1_mm,y1_mm,z1_mm,x2_mm,y2_mm,z2_mm,distance_mm); throws
// InputError naming the file and line.
std::vector<Fiducial> ReadFiducials(const std::string& path);

struct FiducialPair {
  int id = 0;
  double true_mm = 0;
  double estimated_mm = 0;  // 0 when a mark was not seen
  // Located with the true depth at each mark's pixel and the run's poses (0 when not seen).
  double estimated_true_depth_mm = 0;
  int views_a = 0, views_b = 0;
};

struct FiducialScale {
  std::vector<FiducialPair> pairs;
  int measured = 0;       // pairs with both marks seen
  double mean_ratio = 0;  // mean of estimated / true over measured pairs
  double mean_abs_error_pct = 0;
  // Sample standard deviation of the pairs' ratios; 0 with fewer than two pairs.
  double ratio_sd = 0;
  // The standard error of mean_ratio, ratio_sd / √measured (0 with fewer than two pairs).
  double ratio_standard_error() const {
    return measured > 1 ? ratio_sd / std::sqrt(static_cast<double>(measured)) : 0.0;
  }
  // mean_ratio with the marks at their true depth (FiducialPair::estimated_true_depth_mm).
  double mean_ratio_true_depth = 0;
};

// `run_dir` is a pipeline output folder (keyframes/ with depths), `ct_from_cam` the ground-truth
// camera trajectory (poses_gt.tum).
FiducialScale MeasureFiducialScale(const std::string& run_dir,
                                   const std::vector<Fiducial>& fiducials,
                                   const Trajectory& ct_from_cam);

}  // namespace perseus::pipeline

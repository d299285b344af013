// Hand-eye calibration AX = XB (DESIGN §8): the camera's pose on the robot's end effector,
// X = ee_from_cam, from synchronised robot poses base_from_ee(t_i) and camera poses
// world_from_cam(t_i) of the same instants (checkerboard views give world = board, in mm;
// a SLAM trajectory gives world = slam, in its own scale).
//
// For each pair of instants (i, j): A = ee_i_from_ee_j, B = cam_i_from_cam_j, and A X = X B.
// The rotation comes from Park–Martin's closed form over all pairs (the tests check it against
// OpenCV's calibrateHandEye); the translation, and the camera trajectory's scale when it is not
// metric, by linear least squares over all pairs: (R_A − I) t_X − s R_X t_B = −t_A.
#pragma once

#include <cstdint>
#include <vector>

#include "perseus/geometry/se3.h"
#include "perseus/geometry/trajectory.h"

namespace perseus::registration {

struct HandEyeOptions {
  // Estimate the camera trajectory's scale (SLAM input) instead of taking it as metric.
  bool estimate_scale = false;
  // Motion pairs: every pose with every later pose up to this many samples ahead (1 = only
  // consecutive pairs). More pairs average noise; wide rotations condition the problem.
  int max_pair_gap = 10;
  // Pairs whose robot rotation is below this (degrees) carry no rotation information.
  double min_pair_rotation_deg = 2.0;
  // Camera pose times are matched to the robot log by interpolation; a camera pose further
  // than this from a robot sample (ns) is skipped.
  int64_t max_time_gap_ns = 20'000'000;

  bool Check() const;
};

struct HandEyeResult {
  SE3 ee_from_cam;
  double scale = 1.0;   // camera-trajectory units → robot units (1 when metric)
  int num_poses = 0;    // synchronised pose pairs used
  int num_motions = 0;  // motion pairs (A, B) used
  // Residuals of A X = X B over the motion pairs.
  double rotation_rmse_deg = 0.0;
  double translation_rmse_mm = 0.0;
};

// From poses already synchronised (same length, same instants). Throws InputError when there
// are too few poses or motions, or the motions do not rotate about two different axes.
HandEyeResult CalibrateHandEye(const std::vector<SE3>& base_from_ee,
                               const std::vector<SE3>& world_from_cam,
                               const HandEyeOptions& options = {});

// From a robot log and a camera trajectory: the robot pose is interpolated at each camera time
// (shifted by robot_time_offset_ns: robot_t = camera_t + offset).
HandEyeResult CalibrateHandEye(const Trajectory& base_from_ee, const Trajectory& world_from_cam,
                               int64_t robot_time_offset_ns, const HandEyeOptions& options = {});

}  // namespace perseus::registration

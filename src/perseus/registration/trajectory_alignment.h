// Scale and registration to the robot (DESIGN §8): the similarity base_from_slam that carries the
// SLAM keyframe trajectory (arbitrary scale) onto the robot-held camera,
// base_from_cam(t) = base_from_ee(t + offset) · ee_from_cam, in millimetres.
//
// Umeyama's least-squares similarity on the keyframe positions, with two additions that an
// endoscope needs: the camera orientations join the rotation estimate (a camera advancing along
// a lumen moves almost on a line, which leaves the rotation about that line undetermined from
// positions alone), and outlying keyframes are trimmed iteratively. Optionally the clock offset
// between video and robot log is searched.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "perseus/geometry/sim3.h"
#include "perseus/geometry/trajectory.h"

namespace perseus::registration {

struct TrajectoryAlignmentOptions {
  // Estimate the scale (monocular or scale-drifting SLAM); false for a rigid alignment.
  bool with_scale = true;
  // Weight of the orientation term against the (normalised) position term in the rotation.
  double orientation_weight = 1.0;
  // A keyframe is an outlier if its residual exceeds max(min_inlier_threshold_mm,
  // outlier_sigmas × 1.4826 × median residual).
  double min_inlier_threshold_mm = 1.0;
  double outlier_sigmas = 3.0;
  int trim_iterations = 5;
  // Clock offset search: robot_t = slam_t + offset, offset in [-max, +max] by step, then refined
  // to 1/10 of the step.
  bool estimate_time_offset = false;
  int64_t max_time_offset_ns = 250'000'000;
  int64_t time_offset_step_ns = 10'000'000;

  bool Check() const;
};

struct TrajectoryAlignment {
  Sim3 base_from_slam;
  int64_t time_offset_ns = 0;      // robot_t = slam_t + time_offset_ns
  double position_rmse_mm = 0.0;   // over inliers
  double rotation_rmse_deg = 0.0;  // over inliers
  int num_pairs = 0;
  int num_inliers = 0;
  std::vector<bool> inliers;       // per pair, in the order of the SLAM poses that had a match
  std::vector<int64_t> pair_t_ns;  // SLAM time of each pair
};

// Aligns synchronised pose pairs (same instants): dst ≈ S · src for positions, and
// R_dst ≈ R_S · R_src for orientations. Throws InputError with fewer than 3 pairs.
TrajectoryAlignment AlignPoses(const std::vector<SE3>& src_world_from_cam,
                               const std::vector<SE3>& dst_world_from_cam,
                               const TrajectoryAlignmentOptions& options = {});

// Aligns a SLAM trajectory to the robot-held camera. SLAM poses outside the robot log's time
// span are skipped; throws InputError if fewer than 3 overlap (naming both time spans).
TrajectoryAlignment AlignTrajectoryToRobot(const Trajectory& slam_world_from_cam,
                                           const Trajectory& base_from_ee, const SE3& ee_from_cam,
                                           const TrajectoryAlignmentOptions& options = {});

// The robot-held camera's position base_from_ee(t + offset) · ee_from_cam at time t (SLAM clock),
// smoothed: a straight line fitted by least squares to the log's samples within ±half_window_ns
// of t + offset, evaluated there. A robot's per-sample noise averages down by about the square
// root of the samples in the window while motion that is smooth over the window passes (a line
// fits it; curvature over ±0.15 s of an endoscope's motion is far below the noise). Returns
// nothing outside the log's time span or with fewer than 2 samples in the window (then use the
// log interpolated, Trajectory::At). `samples`, when given, receives the number used.
std::optional<Vec3> SmoothedRobotCameraPosition(const Trajectory& base_from_ee,
                                                const SE3& ee_from_cam, int64_t t_ns,
                                                int64_t time_offset_ns, int64_t half_window_ns,
                                                int* samples = nullptr);

// registration.yaml of a run folder: base_from_slam (4×4 similarity) with its scale, position
// and rotation RMSE, inliers / pairs and the clock offset (what `perseus eval` reads).
void WriteRegistrationYaml(const std::string& path, const TrajectoryAlignment& alignment);

}  // namespace perseus::registration

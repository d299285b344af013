// A picture of a run's registration to the robot (`perseus run` writes registration.png when it
// has a robot log), for a user who wants to see before trusting a map in millimetres:
//   left   the camera paths seen from above (the plane of the robot path's two largest spreads):
//          where the robot held the camera, and SLAM's trajectory through the one similarity
//          and, when fitted, with the scale drift removed;
//   right  over time, each pose's distance to the robot's camera (mm), and the scale drift σ(t)
//          relative to the one similarity (%), with its knots.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "perseus/geometry/trajectory.h"
#include "perseus/registration/scale_drift.h"
#include "perseus/registration/trajectory_alignment.h"

namespace perseus::registration {

// What the picture draws, one entry per SLAM pose that the robot log covers (in time order).
struct RegistrationTrack {
  std::vector<double> t_s;             // since the first pose (s)
  std::vector<Vec3> robot_mm;          // base_from_ee(t + offset) · ee_from_cam, base frame
  double smoothing_half_window_s = 0;  // of robot_mm (0: the log as it is)
  std::vector<Vec3> registered_mm;     // SLAM's position through base_from_slam
  std::vector<Vec3> corrected_mm;      // through the scale drift's own similarity (empty: none)
  std::vector<double> knot_t_s, knot_scale;  // σ at the scale drift's knots (empty: none)
};

// `slam` is world_from_cam in the SLAM frame (every pose the alignment was fitted on), `drift`
// the scale drift fitted on the same trajectory or null. Poses outside the robot log are left out.
// With `smoothing_half_window_ns` > 0 the robot's camera is the log smoothed over ± that
// (SmoothedRobotCameraPosition; the log's own value where too few samples are near), so that a
// robot's per-sample noise does not hide how SLAM's path departs from it.
RegistrationTrack MakeRegistrationTrack(const Trajectory& slam, const Trajectory& base_from_ee,
                                        const SE3& ee_from_cam,
                                        const TrajectoryAlignment& alignment,
                                        const ScaleDrift* drift,
                                        int64_t smoothing_half_window_ns = 0);

// The picture (8-bit BGR, width × height). A track with fewer than two poses gives a picture that
// says so.
cv::Mat RenderRegistrationPicture(const RegistrationTrack& track, const std::string& title,
                                  int width = 1600, int height = 560);

}  // namespace perseus::registration

// Exploration trajectories of the endoscope through a phantom, as a smooth continuous pose
// ct_from_cam(t): advance along the lumen at a few mm/s, stop to look around, pull back,
// advance again — never closer to the wall than `min_clearance_mm` (checked against the mesh).
// Smooth: Catmull–Rom splines through seeded waypoints (once a second) of progress along the
// phantom's collision-free path, lateral offset, yaw, pitch and roll.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "perseus/geometry/se3.h"
#include "perseus/sim/phantom.h"
#include "perseus/sim/surface_index.h"

namespace perseus::sim {

struct ExplorationOptions {
  // Length of the trajectory (s); the path is defined a little beyond it on both sides.
  double duration_s = 10.0;
  // Mean forward speed while advancing (mm/s).
  double speed_mm_s = 4.0;
  // Largest yaw / pitch away from the lumen axis while looking around (degrees).
  double look_around_deg = 22.0;
  // Lateral wander of the tip around the path (mm, standard deviation).
  double lateral_mm = 0.4;
  // Smallest allowed distance from the camera centre to the wall (mm).
  double min_clearance_mm = 1.0;
  // Time between spline waypoints (s).
  double waypoint_interval_s = 1.0;
  uint64_t seed = 1;
  bool Check() const;
};

class CameraPath {
 public:
  // ct_from_cam at t_s (any time; clamped to the waypoints' range).
  SE3 At(double t_s) const;
  double duration_s() const { return duration_s_; }
  // Smallest wall clearance found when checking the path at 100 Hz (mm).
  double min_clearance_mm() const { return min_clearance_mm_; }

 private:
  friend CameraPath MakeExplorationPath(const Phantom&, const SurfaceIndex&,
                                        const ExplorationOptions&);
  struct Waypoint {
    double s, off_x, off_y, yaw, pitch, roll;
  };
  Waypoint Eval(double t_s) const;
  std::vector<PathSample> path_;
  std::vector<Waypoint> waypoints_;  // at t = (k - 1) * interval
  double interval_s_ = 1.0, duration_s_ = 0.0, min_clearance_mm_ = 0.0;
};

// Throws InputError if no path with the required clearance can be found.
CameraPath MakeExplorationPath(const Phantom& phantom, const SurfaceIndex& surface,
                               const ExplorationOptions& options);

// Signed distance from p to the phantom's wall: positive inside the lumen.
double WallClearance(const Phantom& phantom, const SurfaceIndex& surface, const Eigen::Vector3d& p);

}  // namespace perseus::sim

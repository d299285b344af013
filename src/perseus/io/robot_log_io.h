// Robot kinematics logs (DESIGN §4): CSV with the header `t_ns,x_mm,y_mm,z_mm,qx,qy,qz,qw`,
// one `base_from_ee` pose per row (typically 100+ Hz, on the robot's own clock). A TUM file
// (seconds, mm) is accepted too.
#pragma once

#include <string>

#include "perseus/geometry/trajectory.h"

namespace perseus {

void WriteRobotLog(const std::string& path, const Trajectory& base_from_ee);

// Reads a CSV robot log (or a TUM file when the first data line has no commas); throws
// InputError naming the file, line and column on malformed rows.
Trajectory ReadRobotLog(const std::string& path);

}  // namespace perseus

// Trajectory files. TUM text (DESIGN §4, readable by evo): one pose per line,
// `t_s tx ty tz qx qy qz qw`, `#` comments; the pose is `world_from_cam`.
#pragma once

#include <cstdint>
#include <string>

#include "perseus/geometry/trajectory.h"

namespace perseus {

// Writes atomically, timestamps in seconds with 9 decimals (exact nanoseconds).
void WriteTum(const std::string& path, const Trajectory& traj);

// Reads and validates (8 finite numbers per line, unit quaternions, increasing times); throws
// InputError naming the file and line.
Trajectory ReadTum(const std::string& path);

// Parses a decimal seconds string ("1700000000.123456789") to nanoseconds without the rounding
// of a double. Throws InputError (with `where` as context) if it is not a number.
int64_t ParseSecondsToNs(const std::string& text, const std::string& where);
std::string FormatNsAsSeconds(int64_t t_ns);

}  // namespace perseus

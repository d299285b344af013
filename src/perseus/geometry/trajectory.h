// Time-stamped poses: a trajectory of `world_from_cam` (or any a_from_b) with interpolation at
// arbitrary times. Times are int64 nanoseconds (DESIGN §3).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "perseus/geometry/se3.h"

namespace perseus {

struct StampedPose {
  int64_t t_ns = 0;
  SE3 pose;
};

class Trajectory {
 public:
  Trajectory() = default;
  // Poses must be sorted by strictly increasing time (checked).
  explicit Trajectory(std::vector<StampedPose> poses);

  // Appends a pose later than the last one (checked).
  void Append(int64_t t_ns, const SE3& pose);

  // The pose at t_ns, interpolated between the two neighbouring samples; std::nullopt outside
  // [first, last] time (no extrapolation).
  std::optional<SE3> At(int64_t t_ns) const;

  // Total distance travelled by the position, in the pose's units.
  double PathLength() const;

  const std::vector<StampedPose>& poses() const { return poses_; }
  size_t size() const { return poses_.size(); }
  bool empty() const { return poses_.empty(); }
  int64_t start_ns() const { return poses_.front().t_ns; }
  int64_t end_ns() const { return poses_.back().t_ns; }

 private:
  std::vector<StampedPose> poses_;
};

}  // namespace perseus

#include "perseus/geometry/trajectory.h"

#include <algorithm>

#include "perseus/util/check.h"

namespace perseus {

Trajectory::Trajectory(std::vector<StampedPose> poses) : poses_(std::move(poses)) {
  for (size_t i = 1; i < poses_.size(); ++i) {
    PERSEUS_CHECK_GT(poses_[i].t_ns, poses_[i - 1].t_ns,
                     "trajectory: timestamps must increase (pose {})", i);
  }
}

void Trajectory::Append(int64_t t_ns, const SE3& pose) {
  if (!poses_.empty()) {
    PERSEUS_CHECK_GT(t_ns, poses_.back().t_ns, "trajectory: timestamps must increase");
  }
  poses_.push_back({t_ns, pose});
}

std::optional<SE3> Trajectory::At(int64_t t_ns) const {
  if (poses_.empty() || t_ns < poses_.front().t_ns || t_ns > poses_.back().t_ns) {
    return std::nullopt;
  }
  auto it = std::lower_bound(poses_.begin(), poses_.end(), t_ns,
                             [](const StampedPose& p, int64_t t) { return p.t_ns < t; });
  if (it->t_ns == t_ns) return it->pose;
  const StampedPose& b = *it;
  const StampedPose& a = *(it - 1);
  const double s = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  return Interpolate(a.pose, b.pose, s);
}

double Trajectory::PathLength() const {
  double length = 0;
  for (size_t i = 1; i < poses_.size(); ++i) {
    length += (poses_[i].pose.translation() - poses_[i - 1].pose.translation()).norm();
  }
  return length;
}

}  // namespace perseus

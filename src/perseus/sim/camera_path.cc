#include "perseus/sim/camera_path.h"

#include <algorithm>
#include <cmath>

#include "perseus/util/check.h"
#include "perseus/util/random.h"

namespace perseus::sim {

bool ExplorationOptions::Check() const {
  PERSEUS_CHECK(duration_s > 0, "trajectory: duration_s must be > 0, found {}", duration_s);
  PERSEUS_CHECK(speed_mm_s > 0 && speed_mm_s < 50,
                "trajectory: speed_mm_s must be in (0, 50), found {}", speed_mm_s);
  PERSEUS_CHECK(look_around_deg >= 0 && look_around_deg < 60,
                "trajectory: look_around_deg must be in [0, 60), found {}", look_around_deg);
  PERSEUS_CHECK(lateral_mm >= 0, "trajectory: lateral_mm must be >= 0");
  PERSEUS_CHECK(min_clearance_mm >= 0, "trajectory: min_clearance_mm must be >= 0");
  PERSEUS_CHECK(waypoint_interval_s > 0.1, "trajectory: waypoint_interval_s must be > 0.1");
  return true;
}

double WallClearance(const Phantom& ph, const SurfaceIndex& surface, const Eigen::Vector3d& p) {
  const ClosestPointResult c = surface.ClosestPoint(p);
  const Eigen::Vector3i& tri = ph.triangles[c.prim];
  const Eigen::Vector3d a = ph.vertices[tri[0]].cast<double>(),
                        b = ph.vertices[tri[1]].cast<double>(),
                        cc = ph.vertices[tri[2]].cast<double>();
  Eigen::Vector3d n = (b - a).cross(cc - a);
  const Eigen::Vector3d vn =
      (ph.normals[tri[0]] + ph.normals[tri[1]] + ph.normals[tri[2]]).cast<double>();
  if (n.dot(vn) < 0) n = -n;
  return n.dot(p - c.point) >= 0 ? c.distance : -c.distance;
}

CameraPath::Waypoint CameraPath::Eval(double t_s) const {
  const double u = std::clamp(t_s / interval_s_ + 1.0, 1.0, waypoints_.size() - 2.0 - 1e-9);
  const size_t i = static_cast<size_t>(std::floor(u));
  const double f = u - i, f2 = f * f, f3 = f2 * f;
  auto cr = [&](double p0, double p1, double p2, double p3) {
    return 0.5 * (2 * p1 + (-p0 + p2) * f + (2 * p0 - 5 * p1 + 4 * p2 - p3) * f2 +
                  (-p0 + 3 * p1 - 3 * p2 + p3) * f3);
  };
  const Waypoint& a = waypoints_[i - 1];
  const Waypoint& b = waypoints_[i];
  const Waypoint& c = waypoints_[i + 1];
  const Waypoint& d = waypoints_[i + 2];
  return {cr(a.s, b.s, c.s, d.s),
          cr(a.off_x, b.off_x, c.off_x, d.off_x),
          cr(a.off_y, b.off_y, c.off_y, d.off_y),
          cr(a.yaw, b.yaw, c.yaw, d.yaw),
          cr(a.pitch, b.pitch, c.pitch, d.pitch),
          cr(a.roll, b.roll, c.roll, d.roll)};
}

SE3 CameraPath::At(double t_s) const {
  const Waypoint w = Eval(t_s);
  const PathSample p = InterpolatePath(path_, w.s);
  const Eigen::Vector3d up = p.tangent.cross(p.lateral);
  Eigen::Matrix3d base;
  base.col(0) = p.lateral;
  base.col(1) = up;
  base.col(2) = p.tangent;
  const Eigen::Matrix3d turn = (Eigen::AngleAxisd(w.roll, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(w.yaw, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(w.pitch, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  return SE3(Mat3(base * turn), p.position + w.off_x * p.lateral + w.off_y * up);
}

CameraPath MakeExplorationPath(const Phantom& phantom, const SurfaceIndex& surface,
                               const ExplorationOptions& options) {
  options.Check();
  PERSEUS_CHECK(phantom.path.size() >= 2, "trajectory: the phantom has no path");
  CameraPath cp;
  cp.path_ = phantom.path;
  cp.interval_s_ = options.waypoint_interval_s;
  cp.duration_s_ = options.duration_s;
  Rng rng(MixSeed(options.seed, 0x7A3));
  const double lo = phantom.explore_start_mm, hi = phantom.explore_end_mm;
  const double dt = options.waypoint_interval_s;
  const double look = options.look_around_deg * M_PI / 180.0;
  const int n = static_cast<int>(std::ceil(options.duration_s / dt)) + 4;
  double s = lo + rng.Uniform(0.0, 3.0);
  double roll = rng.Uniform(-0.3, 0.3);
  enum class Phase { kAdvance, kLook, kPullBack } phase = Phase::kAdvance;
  int phase_left = 2;
  for (int k = 0; k < n; ++k) {
    CameraPath::Waypoint w{};
    if (k > 1) {
      if (--phase_left <= 0) {
        const double r = rng.Uniform();
        if (phase != Phase::kAdvance) {
          phase = Phase::kAdvance;
          phase_left = static_cast<int>(rng.UniformInt(2, 3));
        } else if (r < 0.45) {
          phase = Phase::kLook;
          phase_left = static_cast<int>(rng.UniformInt(1, 2));
        } else if (r < 0.75) {
          phase = Phase::kPullBack;
          phase_left = static_cast<int>(rng.UniformInt(1, 2));
        } else {
          phase_left = static_cast<int>(rng.UniformInt(1, 2));
        }
      }
      if (s >= hi - 0.5) phase = Phase::kPullBack;
      double v = options.speed_mm_s * rng.Uniform(0.7, 1.3);
      if (phase == Phase::kLook) v *= 0.15;
      if (phase == Phase::kPullBack) v = -0.8 * options.speed_mm_s;
      s = std::clamp(s + v * dt, lo, hi);
    }
    const double amp = phase == Phase::kLook ? look : 0.3 * look;
    w.s = s;
    w.yaw = rng.Uniform(-amp, amp);
    w.pitch = rng.Uniform(-amp, amp);
    roll += rng.Normal(0.0, 0.08);
    w.roll = roll;
    w.off_x = rng.Normal(0.0, options.lateral_mm);
    w.off_y = rng.Normal(0.0, options.lateral_mm);
    cp.waypoints_.push_back(w);
  }
  // Keep clear of the wall: shrink the lateral offsets near any violation, then check again.
  for (int attempt = 0; attempt < 12; ++attempt) {
    double worst = 1e9;
    std::vector<bool> bad(cp.waypoints_.size(), false);
    for (double t = -0.5; t <= options.duration_s + 0.5; t += 0.01) {
      const double c = WallClearance(phantom, surface, cp.At(t).translation());
      worst = std::min(worst, c);
      if (c < options.min_clearance_mm) {
        const int i = static_cast<int>(std::floor(t / dt)) + 1;
        for (int j = i - 1; j <= i + 2; ++j) {
          if (j >= 0 && j < static_cast<int>(bad.size())) bad[j] = true;
        }
      }
    }
    cp.min_clearance_mm_ = worst;
    if (worst >= options.min_clearance_mm) return cp;
    for (size_t j = 0; j < bad.size(); ++j) {
      if (!bad[j]) continue;
      cp.waypoints_[j].off_x *= 0.5;
      cp.waypoints_[j].off_y *= 0.5;
      if (attempt > 5) cp.waypoints_[j].off_x = cp.waypoints_[j].off_y = 0;
    }
  }
  PERSEUS_THROW_INPUT(
      "trajectory: could not keep {} mm from the wall of the {} phantom (closest {:.2f} mm); "
      "another seed makes another phantom",
      options.min_clearance_mm, PhantomKindName(phantom.kind), cp.min_clearance_mm_);
}

}  // namespace perseus::sim

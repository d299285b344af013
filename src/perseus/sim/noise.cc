#include "perseus/sim/noise.h"

#include <cmath>

#include "perseus/util/random.h"

namespace perseus::sim {
namespace {

double Fade(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }

}  // namespace

double Noise3::Lattice(int64_t x, int64_t y, int64_t z) const {
  const uint64_t h =
      MixSeed(MixSeed(MixSeed(seed_, static_cast<uint64_t>(x)), static_cast<uint64_t>(y)),
              static_cast<uint64_t>(z));
  return static_cast<double>(h >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

double Noise3::Value(const Eigen::Vector3d& p) const {
  const double fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy),
                iz = static_cast<int64_t>(fz);
  const double u = Fade(p.x() - fx), v = Fade(p.y() - fy), w = Fade(p.z() - fz);
  auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
  const double x00 = lerp(Lattice(ix, iy, iz), Lattice(ix + 1, iy, iz), u);
  const double x10 = lerp(Lattice(ix, iy + 1, iz), Lattice(ix + 1, iy + 1, iz), u);
  const double x01 = lerp(Lattice(ix, iy, iz + 1), Lattice(ix + 1, iy, iz + 1), u);
  const double x11 = lerp(Lattice(ix, iy + 1, iz + 1), Lattice(ix + 1, iy + 1, iz + 1), u);
  return lerp(lerp(x00, x10, v), lerp(x01, x11, v), w);
}

double Noise3::Fbm(const Eigen::Vector3d& p, int octaves, double gain) const {
  double sum = 0, amp = 1, norm = 0;
  Eigen::Vector3d q = p;
  for (int i = 0; i < octaves; ++i) {
    sum += amp * Value(q + Eigen::Vector3d(17.3 * i, -9.1 * i, 4.7 * i));
    norm += amp;
    amp *= gain;
    q *= 2.03;
  }
  return sum / norm * 1.6;
}

double Noise3::Ridge(const Eigen::Vector3d& p, double width) const {
  const double n = Value(p) + 0.35 * Value(p * 2.1 + Eigen::Vector3d(3.3, 1.7, -5.2));
  return 1.0 - SmoothStep(0.0, width, std::abs(n));
}

}  // namespace perseus::sim

// Seeded procedural noise for phantom shapes and tissue textures: smooth value noise on a
// lattice (quintic interpolation of hashed lattice values), fractal sums of it, and a ridged
// variant whose thin zero-crossings look like branching vessel networks. Deterministic: the
// same seed and point give the same value on every machine.
#pragma once

#include <cstdint>

#include <Eigen/Core>

namespace perseus::sim {

class Noise3 {
 public:
  explicit Noise3(uint64_t seed) : seed_(seed) {}

  // Smooth noise in [-1, 1] with features about 1 unit apart.
  double Value(const Eigen::Vector3d& p) const;
  // Fractal sum of `octaves` octaves (each twice the frequency, `gain` times the amplitude),
  // normalised to about [-1, 1].
  double Fbm(const Eigen::Vector3d& p, int octaves = 4, double gain = 0.5) const;
  // 1 on thin lines where a two-octave noise crosses zero, falling to 0 at `width` from them.
  double Ridge(const Eigen::Vector3d& p, double width) const;

 private:
  double Lattice(int64_t x, int64_t y, int64_t z) const;
  uint64_t seed_;
};

inline double SmoothStep(double e0, double e1, double x) {
  double t = (x - e0) / (e1 - e0);
  t = t < 0 ? 0 : (t > 1 ? 1 : t);
  return t * t * (3 - 2 * t);
}

}  // namespace perseus::sim

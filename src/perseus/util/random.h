// Seeded random numbers. Every random choice in PERSEUS takes an Rng (or a seed) explicitly, so
// a run is reproducible from its options; there is no global generator.
#pragma once

#include <cstdint>
#include <random>

#include <Eigen/Core>

namespace perseus {

class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}

  // Uniform in [lo, hi).
  double Uniform(double lo = 0.0, double hi = 1.0) {
    return std::uniform_real_distribution<double>(lo, hi)(engine_);
  }
  // Uniform integer in [lo, hi] (inclusive).
  int64_t UniformInt(int64_t lo, int64_t hi) {
    return std::uniform_int_distribution<int64_t>(lo, hi)(engine_);
  }
  double Normal(double mean = 0.0, double stddev = 1.0) {
    return std::normal_distribution<double>(mean, stddev)(engine_);
  }
  template <int N>
  Eigen::Matrix<double, N, 1> NormalVector(double stddev = 1.0) {
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v[i] = Normal(0.0, stddev);
    return v;
  }
  // A seed for a child generator, so sub-components get independent streams.
  uint64_t Fork() { return engine_(); }

  std::mt19937_64& engine() { return engine_; }

 private:
  std::mt19937_64 engine_;
};

// Mixes several integers into one well-spread 64-bit seed (splitmix64).
uint64_t MixSeed(uint64_t a, uint64_t b = 0);

}  // namespace perseus

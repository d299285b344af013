// Wall-clock timing: a Stopwatch and a ScopedTimer that adds its lifetime to a counter.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace perseus {

class Stopwatch {
 public:
  Stopwatch() : start_(Clock::now()) {}
  void Restart() { start_ = Clock::now(); }
  double ElapsedSeconds() const {
    return std::chrono::duration<double>(Clock::now() - start_).count();
  }
  double ElapsedMs() const { return ElapsedSeconds() * 1e3; }
  int64_t ElapsedNs() const {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start_).count();
  }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_;
};

// Adds the time between construction and destruction to *accumulator_s (seconds), or logs it
// at debug level with `label` when no accumulator is given.
class ScopedTimer {
 public:
  explicit ScopedTimer(double* accumulator_s) : accumulator_s_(accumulator_s) {}
  explicit ScopedTimer(std::string label) : label_(std::move(label)) {}
  ~ScopedTimer();
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  Stopwatch watch_;
  double* accumulator_s_ = nullptr;
  std::string label_;
};

}  // namespace perseus

#include "perseus/util/timer.h"

#include "perseus/util/logging.h"

namespace perseus {

ScopedTimer::~ScopedTimer() {
  const double s = watch_.ElapsedSeconds();
  if (accumulator_s_ != nullptr) {
    *accumulator_s_ += s;
  } else {
    spdlog::debug("{}: {:.3f} ms", label_, s * 1e3);
  }
}

}  // namespace perseus

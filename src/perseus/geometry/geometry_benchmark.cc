#include <benchmark/benchmark.h>

#include "perseus/geometry/se3.h"
#include "perseus/geometry/sim3.h"

namespace perseus {
namespace {

void BM_SE3ExpLog(benchmark::State& state) {
  Vec6 xi;
  xi << 0.1, -0.2, 0.3, 0.05, 0.4, -0.1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(SE3::Exp(xi).Log());
  }
}
BENCHMARK(BM_SE3ExpLog);

void BM_Sim3ExpLog(benchmark::State& state) {
  Vec7 xi;
  xi << 0.1, -0.2, 0.3, 0.05, 0.4, -0.1, 0.2;
  for (auto _ : state) {
    benchmark::DoNotOptimize(Sim3::Exp(xi).Log());
  }
}
BENCHMARK(BM_Sim3ExpLog);

}  // namespace
}  // namespace perseus

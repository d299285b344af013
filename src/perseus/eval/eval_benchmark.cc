// Reconstruction metrics (closest-point distances both ways: median, Chamfer, Hausdorff,
// coverage) of an N-point reconstruction against an N-point CT cloud, k-d trees included.
// The default run uses 100k points; the 1M figure:
// --benchmark_filter=SurfaceMetrics/1000000
#include <cmath>

#include <benchmark/benchmark.h>

#include "perseus/eval/surface_metrics.h"
#include "perseus/util/random.h"

namespace perseus::eval {
namespace {

// A bumpy tube of about n points, 90 mm long. `ordered` walks it ring by ring with jitter, like
// the vertex order of a CT mesh or the pixel order of a reconstruction; otherwise the points come
// in random order (the worst case for the caches).
PointCloud Tube(Rng& rng, int64_t n, double offset, bool ordered) {
  PointCloud c;
  c.points.reserve(n);
  const int64_t rings = static_cast<int64_t>(std::sqrt(n * 90.0 / (2 * M_PI * 9)));
  const int64_t per_ring = std::max<int64_t>(1, n / rings);
  for (int64_t i = 0; i < n; ++i) {
    double a, z;
    if (ordered) {
      z = (i / per_ring + rng.Uniform()) * 90.0 / rings;
      a = ((i % per_ring) + rng.Uniform()) * 2 * M_PI / per_ring;
    } else {
      a = rng.Uniform(0, 2 * M_PI);
      z = rng.Uniform(0, 90);
    }
    const double r = 9.0 + 0.6 * std::sin(z * 1.3) + offset + rng.Normal(0, 0.1 * (offset > 0));
    c.points.emplace_back(r * std::cos(a), r * std::sin(a), z);
  }
  return c;
}

void BM_SurfaceMetrics(benchmark::State& state) {
  Rng rng(1);
  const bool ordered = state.range(1) != 0;
  const PointCloud ct = Tube(rng, state.range(0), 0.0, ordered);
  const PointCloud rec = Tube(rng, state.range(0), 0.2, ordered);
  for (auto _ : state) {
    std::vector<float> d;
    const SurfaceMetrics m = ComputeSurfaceMetrics(rec, ct, {}, &d);
    benchmark::DoNotOptimize(m.chamfer_mm);
    state.counters["chamfer_mm"] = m.chamfer_mm;
    state.counters["coverage"] = m.coverage;
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_SurfaceMetrics)->Args({100000, 1})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SurfaceMetrics)
    ->Args({1000000, 1})
    ->Args({1000000, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace
}  // namespace perseus::eval

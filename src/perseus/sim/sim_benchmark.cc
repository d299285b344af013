// Frames per second of the renderer (image + depth + labels) at 640×480, default difficulty.
#include <benchmark/benchmark.h>

#include "perseus/sim/renderer.h"

namespace perseus::sim {
namespace {

void RenderFrames(benchmark::State& state, PhantomKind kind, bool submerged) {
  PhantomOptions po;
  po.kind = kind;
  po.seed = 1;
  const Phantom ph = MakePhantom(po);
  RenderOptions o = RenderOptionsForDifficulty(Difficulty::kReal);
  o.submerged = submerged;
  const Renderer r(ph, MakeEndoscopeCamera(640, 480), o);
  int i = 0;
  for (auto _ : state) {
    const double s = ph.explore_start_mm + (i % 100) * 0.2;
    const PathSample p = ph.PathAt(s);
    Eigen::Matrix3d R;
    R.col(0) = p.lateral;
    R.col(1) = p.tangent.cross(p.lateral);
    R.col(2) = p.tangent;
    RenderedFrame f = r.Render(SE3(R, p.position), i++);
    benchmark::DoNotOptimize(f.image.data);
  }
  state.counters["fps"] = benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}

void BM_SimRenderCao640x480(benchmark::State& s) { RenderFrames(s, PhantomKind::kCao, false); }
void BM_SimRenderBph640x480(benchmark::State& s) { RenderFrames(s, PhantomKind::kBph, false); }
void BM_SimRenderBphSubmerged640x480(benchmark::State& s) {
  RenderFrames(s, PhantomKind::kBph, true);
}
BENCHMARK(BM_SimRenderCao640x480)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
BENCHMARK(BM_SimRenderBph640x480)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
BENCHMARK(BM_SimRenderBphSubmerged640x480)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

}  // namespace
}  // namespace perseus::sim

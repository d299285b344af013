// One dense-BA Gauss–Newton iteration at the frontend's size: 25 keyframes, 48×48 grid,
// ~100 edges (DESIGN §6).
#include <benchmark/benchmark.h>

#include "perseus/slam/dense_ba.h"
#include "perseus/slam/synthetic_ba_problem.h"

namespace perseus::slam {
namespace {

void BM_DenseBAIteration(benchmark::State& state) {
  Rng rng(7);
  SyntheticBAProblemOptions o;
  o.num_keyframes = 25;
  o.grid_width = o.grid_height = 48;
  o.focal = 40;
  o.step_forward = 0.02;
  o.step_sideways = 0.01;
  o.max_edge_gap = 2;
  SyntheticBAProblem P = MakeSyntheticBAProblem(o, rng);
  const std::vector<BAEdge> edges = P.Edges();
  DenseBAOptions opt;
  opt.iterations = 1;
  opt.parallel = state.range(0) != 0;
  DenseBASummary last;
  for (auto _ : state) {
    state.PauseTiming();
    SyntheticBAProblem Q = P;
    std::vector<BAKeyframe> kfs = Q.Keyframes(2);
    state.ResumeTiming();
    last = RunDenseBA(Q.cam, kfs, edges, opt);
    benchmark::DoNotOptimize(Q.depths[3][100]);
  }
  state.counters["edges"] = static_cast<double>(edges.size());
  state.counters["linearize_ms"] = last.linearize_ms;
  state.counters["schur_ms"] = last.schur_ms;
  state.counters["solve_ms"] = last.solve_ms;
}
BENCHMARK(BM_DenseBAIteration)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace perseus::slam

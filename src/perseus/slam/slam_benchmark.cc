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

// The whole frontend on a synthetic 384×384 sequence (48×48 grid), frames per second.
#include "perseus/geometry/so3.h"
#include "perseus/slam/slam.h"
#include "perseus/slam/synthetic_scene.h"

namespace perseus::slam {
namespace {

void BM_SlamFrontend384(benchmark::State& state) {
  Rng rng(3);
  SyntheticScene scene(SyntheticSceneOptions(), rng);
  const PinholeCamera cam(384, 384, 220, 220, 191.5, 191.5);
  const int frames = 90;
  std::vector<cv::Mat> images;
  for (int k = 0; k < frames; ++k) {
    const double a = 0.02 * k;
    const SE3 pose(so3::Exp(Vec3(0.05 * std::sin(a), 0.1 * std::sin(0.7 * a), 0.05 * a)),
                   Vec3(0.6 * std::sin(a), 0.2 * (1 - std::cos(a)), 0.01 * k));
    cv::Mat img, depth;
    scene.Render(cam, pose, &img, &depth, &rng);
    images.push_back(img);
  }
  SlamTiming timing;
  size_t keyframes = 0;
  for (auto _ : state) {
    SlamOptions o;
    o.global_ba = false;
    o.refine_non_keyframes = false;
    Slam slam(cam, o);
    for (int k = 0; k < frames; ++k) slam.Track({images[k], {}, {}, int64_t(k) * 33333333});
    slam.Finish();
    timing = slam.timing();
    keyframes = slam.keyframes().size();
  }
  state.counters["fps"] = timing.frames / timing.frontend_s;
  state.counters["keyframes"] = static_cast<double>(keyframes);
}
BENCHMARK(BM_SlamFrontend384)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace perseus::slam

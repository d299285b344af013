// The SLAM system's costs at the frontend's size (384×384 input, 48×48 grid, DESIGN §6): one
// dense-BA iteration, one edge's correspondence, and the whole frontend.
#include <benchmark/benchmark.h>

#include <opencv2/imgproc.hpp>

#include "perseus/geometry/so3.h"
#include "perseus/slam/correspondence.h"
#include "perseus/slam/dense_ba.h"
#include "perseus/slam/slam.h"
#include "perseus/slam/synthetic_ba_problem.h"
#include "perseus/slam/synthetic_scene.h"

namespace perseus::slam {
namespace {

// One dense-BA Gauss–Newton iteration: 25 keyframes, ~100 edges.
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

// The whole frontend on a synthetic 384×384 sequence (48×48 grid), frames per second.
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
    for (int k = 0; k < frames; ++k) slam.Track({images[k], {}, {}, int64_t(k) * 33333333, {}});
    slam.Finish();
    timing = slam.timing();
    keyframes = slam.keyframes().size();
  }
  state.counters["fps"] = timing.frames / timing.frontend_s;
  state.counters["keyframes"] = static_cast<double>(keyframes);
}
BENCHMARK(BM_SlamFrontend384)->Iterations(1)->Unit(benchmark::kMillisecond);

// One edge's correspondence at the frontend's size (384×384 input, 48×48 grid, 192×192 flow):
// prediction, warp, forward and backward DIS side by side, composition and confidence.
void BM_EdgeCorrespondence384(benchmark::State& state) {
  Rng rng(5);
  SyntheticScene scene(SyntheticSceneOptions(), rng);
  const PinholeCamera cam(384, 384, 220, 220, 191.5, 191.5);
  const SE3 pose_i;
  const SE3 pose_j(so3::Exp(Vec3(0.01, -0.02, 0.01)), Vec3(0.08, 0.03, 0.1));
  cv::Mat img_i, depth_i, img_j, depth_j;
  scene.Render(cam, pose_i, &img_i, &depth_i, &rng);
  scene.Render(cam, pose_j, &img_j, &depth_j, &rng);
  const GridCamera grid = GridCamera::FromInput(384, 384, 220, 220, 191.5, 191.5, 8);
  cv::Mat depth_grid;
  cv::resize(depth_i, depth_grid, cv::Size(grid.width, grid.height), 0, 0, cv::INTER_AREA);
  std::vector<float> inv_depth(grid.size());
  for (int p = 0; p < grid.size(); ++p) inv_depth[p] = 1.0f / depth_grid.at<float>(p);
  const CorrespondenceOptions o;
  const CorrespondenceFrame fi = MakeCorrespondenceFrame(img_i, cv::Mat(), grid, o);
  const CorrespondenceFrame fj = MakeCorrespondenceFrame(img_j, cv::Mat(), grid, o);
  auto estimator = CreateFlowCorrespondence(grid, o);
  EdgeMeasurement m;
  for (auto _ : state) {
    m = estimator->Estimate(fi, fj, pose_i, pose_j, inv_depth.data());
    benchmark::DoNotOptimize(m.target.data());
  }
  state.counters["confident"] = m.confident_fraction;
}
BENCHMARK(BM_EdgeCorrespondence384)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace perseus::slam

// What the live view costs the SLAM thread once a second: every keyframe's grid placed with its
// pose and labelled (LiveMapLayers), then encoded for the page (MapViewerData), for runs of 20,
// 80 and 190 keyframes (the demo, a bench sequence, the 80-s airway video) on the 48 × 48 grid of
// the default 384-px input. And what map.html's data costs at the end of a run, for maps of 0.4
// to 3 million points (thinned to the page's 400 000).
#include <benchmark/benchmark.h>

#include "perseus/mapping/map_viewer.h"
#include "perseus/pipeline/live_view.h"
#include "perseus/util/random.h"

namespace perseus::pipeline {
namespace {

const std::vector<mapping::ClassInfo> kClasses = {{0, "background", Color8(0, 0, 0)},
                                                  {1, "tumour", Color8(255, 60, 60)}};

void BM_LiveViewUpdate(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const slam::GridCamera grid = slam::GridCamera::FromInput(384, 384, 190, 190, 191.5, 191.5, 8);
  Rng rng(3);
  std::vector<slam::KeyframeResult> kfs(n);
  std::map<int, cv::Mat> labels;
  for (int k = 0; k < n; ++k) {
    kfs[k].frame_index = 8 * k;
    kfs[k].world_from_cam = SE3(Eigen::Quaterniond::Identity(), Vec3(0, 0, 0.5 * k));
    kfs[k].inv_depth = cv::Mat(grid.height, grid.width, CV_32F);
    for (int p = 0; p < grid.size(); ++p) {
      kfs[k].inv_depth.at<float>(p) = static_cast<float>(1.0 / rng.Uniform(3, 20));
    }
    kfs[k].image = cv::Mat(384, 384, CV_8UC3, cv::Scalar(40, 80, 160));
    labels[8 * k] = cv::Mat(384, 384, CV_8U, cv::Scalar(0));
    labels[8 * k](cv::Rect(0, 0, 96, 384)).setTo(1);
  }
  const mapping::MapViewerOptions viewer;
  size_t bytes = 0;
  for (auto _ : state) {
    const std::string data =
        mapping::MapViewerData(LiveMapLayers(kfs, grid, labels, kClasses), {}, viewer);
    bytes = data.size();
    benchmark::DoNotOptimize(data.data());
  }
  state.counters["MB_per_update"] = bytes / 1e6;
}
BENCHMARK(BM_LiveViewUpdate)->Arg(20)->Arg(80)->Arg(190)->Unit(benchmark::kMillisecond);

void BM_MapViewerData(benchmark::State& state) {
  const int64_t n = state.range(0);
  Rng rng(5);
  mapping::ViewerLayer tissue{"tissue", {}, {}}, tumour{"tumour", {}, {}, true};
  for (int64_t i = 0; i < n; ++i) {
    mapping::ViewerLayer& layer = i % 10 == 0 ? tumour : tissue;
    layer.points.emplace_back(rng.Uniform(0, 80), rng.Uniform(-10, 10), rng.Uniform(-10, 10));
    layer.colors.push_back(Color8(200, 120, 100));
  }
  const std::vector<mapping::ViewerLayer> layers = {tissue, tumour};
  const mapping::MapViewerOptions viewer;
  for (auto _ : state) {
    const std::string data = mapping::MapViewerData(layers, {}, viewer);
    benchmark::DoNotOptimize(data.data());
  }
}
BENCHMARK(BM_MapViewerData)->Arg(400'000)->Arg(3'000'000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace perseus::pipeline

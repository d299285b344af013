// Per-frame cost of the preprocessing (issue 4 target: <= 2 ms per 640x480 frame).
#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include "perseus/camera/preprocessor.h"

namespace perseus {
namespace {

void BM_PreprocessFrame(benchmark::State& state) {
  const int out = static_cast<int>(state.range(0));
  const FisheyeCamera cam(640, 480, 205.0, 204.0, 321.3, 238.6,
                          Eigen::Vector4d(0.03, -0.012, 0.004, -0.0008));
  PreprocessorOptions opt;
  opt.circle = EndoscopeCircle{321.0, 239.0, 225.0};
  opt.output_width = out;
  opt.output_height = out;
  const Preprocessor pre(cam, opt);
  cv::Mat raw(480, 640, CV_8UC3);
  cv::randu(raw, cv::Scalar::all(0), cv::Scalar::all(255));
  for (auto _ : state) {
    Preprocessor::Frame f = pre.Process(raw);
    benchmark::DoNotOptimize(f.image.data);
  }
  state.SetLabel("640x480 fisheye BGR -> " + std::to_string(out) + "x" + std::to_string(out));
}
BENCHMARK(BM_PreprocessFrame)->Arg(384)->Arg(512)->Unit(benchmark::kMillisecond);

void BM_PreprocessorSetup(benchmark::State& state) {
  const FisheyeCamera cam(640, 480, 205.0, 204.0, 321.3, 238.6,
                          Eigen::Vector4d(0.03, -0.012, 0.004, -0.0008));
  PreprocessorOptions opt;
  opt.circle = EndoscopeCircle{321.0, 239.0, 225.0};
  for (auto _ : state) {
    Preprocessor pre(cam, opt);
    benchmark::DoNotOptimize(pre.output_camera().fx());
  }
}
BENCHMARK(BM_PreprocessorSetup)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace perseus

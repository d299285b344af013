// Inference time per frame (a 384x384 preprocessed frame in, maps at 384x384 out: resize, model,
// softmax / depth conversion, resize back) for each model and runtime, with 1 and 2 threads: the
// committed demo models (models/) and the test fixtures.
// Run: perseus_benchmarks --benchmark_filter='BM_Segment|BM_Depth'
#include <filesystem>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include "perseus/models/depth_estimator.h"
#include "perseus/models/network.h"
#include "perseus/models/segmenter.h"

namespace perseus::models {
namespace {

std::string SourceDir() {
  const char* env = std::getenv("PERSEUS_SOURCE_DIR");
  return env ? env : PERSEUS_MODELS_SOURCE_DIR;
}

cv::Mat Frame() {
  // A preprocessed-size frame with some texture (inference time does not depend on content).
  cv::Mat frame(384, 384, CV_8UC3);
  cv::randu(frame, 0, 255);
  return frame;
}

void BM_Segment(benchmark::State& state, const std::string& card) {
  const std::string path = SourceDir() + "/" + card;
  if (!std::filesystem::exists(path)) return state.SkipWithError(("missing " + path).c_str());
  const ModelCard c = ReadModelCard(path);
  if (c.runtime == Runtime::kTorchScript && !TorchScriptAvailable()) {
    return state.SkipWithError("built without LibTorch");
  }
  ModelOptions options;
  options.num_threads = static_cast<int>(state.range(0));
  const auto seg = CreateSegmenter(c, options);
  const cv::Mat frame = Frame();
  // LibTorch's profiling executor optimises the graph during the first runs.
  for (int i = 0; i < 5; ++i) seg->Segment(frame);
  for (auto _ : state) benchmark::DoNotOptimize(seg->Segment(frame).labels.data);
  state.SetLabel(c.name + " " + ToString(c.runtime) + " " + std::to_string(c.input_width) + "x" +
                 std::to_string(c.input_height) + ", " + std::to_string(state.range(0)) +
                 " threads, 384x384 frame");
}

void BM_Depth(benchmark::State& state, const std::string& card) {
  const std::string path = SourceDir() + "/" + card;
  if (!std::filesystem::exists(path)) return state.SkipWithError(("missing " + path).c_str());
  const ModelCard c = ReadModelCard(path);
  if (c.runtime == Runtime::kTorchScript && !TorchScriptAvailable()) {
    return state.SkipWithError("built without LibTorch");
  }
  ModelOptions options;
  options.num_threads = static_cast<int>(state.range(0));
  const auto est = CreateDepthEstimator(c, options);
  const cv::Mat frame = Frame();
  for (int i = 0; i < 5; ++i) est->Estimate(frame);
  for (auto _ : state) benchmark::DoNotOptimize(est->Estimate(frame).depth_mm.data);
  state.SetLabel(c.name + " " + ToString(c.runtime) + " " + std::to_string(c.input_width) + "x" +
                 std::to_string(c.input_height) + ", " + std::to_string(state.range(0)) +
                 " threads, 384x384 frame");
}

BENCHMARK_CAPTURE(BM_Segment, cao_onnx, "models/perseus_seg_cao.yaml")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Segment, cao_torchscript, "models/perseus_seg_cao_ts.yaml")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Segment, bph_onnx, "models/perseus_seg_bph.yaml")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Segment, bph_torchscript, "models/perseus_seg_bph_ts.yaml")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Depth, onnx, "models/perseus_depth.yaml")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Depth, torchscript, "models/perseus_depth_ts.yaml")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Segment, fixture_onnx, "src/perseus/models/testdata/tiny_seg.yaml")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Segment, fixture_torchscript, "src/perseus/models/testdata/tiny_seg_ts.yaml")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace perseus::models

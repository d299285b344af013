#include "perseus/models/model_card.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "perseus/models/test_util.h"
#include "perseus/util/check.h"

namespace perseus::models {
namespace {

using testing::Fixture;
using ::testing::HasSubstr;
using testing::WriteCardVariant;

std::string ErrorOf(const std::string& card_path) {
  try {
    ReadModelCard(card_path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ModelCard, ReadsEveryFieldOfTheFixture) {
  const ModelCard card = ReadModelCard(Fixture("tiny_seg.yaml"));
  EXPECT_EQ(card.name, "tiny-seg");
  EXPECT_EQ(card.task, Task::kSegmentation);
  EXPECT_EQ(card.runtime, Runtime::kOnnx);
  EXPECT_EQ(card.model_path, Fixture("tiny_seg.onnx"));
  EXPECT_EQ(card.input_width, 32);
  EXPECT_EQ(card.input_height, 32);
  EXPECT_EQ(card.color_order, ColorOrder::kRgb);
  EXPECT_NEAR(card.input_scale, 1.0 / 255.0, 1e-12);
  EXPECT_DOUBLE_EQ(card.mean[1], 0.456);
  EXPECT_DOUBLE_EQ(card.std[2], 0.225);
  EXPECT_EQ(card.resize, Interpolation::kArea);
  EXPECT_EQ(card.output_kind, OutputKind::kLogits);
  ASSERT_EQ(card.classes.size(), 3u);
  EXPECT_EQ(card.classes[1].name, "tumour");
  EXPECT_EQ(card.classes[1].rgb[0], 255);
  EXPECT_EQ(card.classes[1].rgb[1], 64);
  EXPECT_EQ(card.OutputChannels(), 3);
  EXPECT_EQ(card.resize_back, Interpolation::kLinear);
  EXPECT_EQ(card.focal_px, 0.0);  // not given: frames are only resized

  const ModelCard depth = ReadModelCard(Fixture("tiny_depth_ts.yaml"));
  EXPECT_EQ(depth.task, Task::kDepth);
  EXPECT_EQ(depth.runtime, Runtime::kTorchScript);
  EXPECT_EQ(depth.output_kind, OutputKind::kDepthMm);
  EXPECT_EQ(depth.OutputChannels(), 1);
  EXPECT_DOUBLE_EQ(depth.max_depth_mm, 1000.0);
}

TEST(ModelCard, MissingCardFileNamesIt) {
  EXPECT_THAT(ErrorOf("/nonexistent/card.yaml"),
              HasSubstr("model card: /nonexistent/card.yaml does not exist"));
}

TEST(ModelCard, EachBadFieldGivesOneClearError) {
  const std::string dir = perseus::testing::TempDir();
  struct Case {
    std::string fixture, from, to, expected;
  };
  const std::vector<Case> cases = {
      {"tiny_seg.yaml", "runtime: onnx", "runtime: tensorrt",
       "field 'runtime': expected one of onnx | precomputed | torchscript, found 'tensorrt'"},
      {"tiny_seg.yaml", "  width: 32\n", "", "field 'input.width' is missing"},
      {"tiny_seg.yaml", "  width: 32", "  width: wide",
       "field 'input.width': expected a positive integer, found 'wide'"},
      {"tiny_seg.yaml", "  height: 32", "  height: -4", "field 'input.width/height'"},
      {"tiny_seg.yaml", "layout: NCHW", "layout: NHWC",
       "field 'input.layout': expected NCHW, found 'NHWC'"},
      {"tiny_seg.yaml", "mean: [0.485, 0.456, 0.406]", "mean: [0.5, 0.5]",
       "field 'input.mean': expected a list of 3 numbers"},
      {"tiny_seg.yaml", "std: [0.229, 0.224, 0.225]", "std: [0.229, 0, 0.225]",
       "field 'input.std[1]': expected a positive number"},
      {"tiny_seg.yaml", "kind: logits", "kind: depth_mm",
       "field 'output.kind': expected one of logits | probabilities, found 'depth_mm'"},
      {"tiny_seg.yaml", "color: [255, 64, 64]", "color: [300, 64, 64]",
       "field 'output.classes[1].color': expected values in 0..255"},
      {"tiny_seg.yaml", "format: perseus-model-card-1", "format: other",
       "field 'format': expected 'perseus-model-card-1'"},
      {"tiny_seg.yaml", "  resize: area", "  resize: area\n  focal_px: -3",
       "field 'input.focal_px': expected a positive number, found -3"},
      {"tiny_seg.yaml", "  resize: area", "  resize: area\n  focal_px: wide",
       "field 'input.focal_px': expected a positive number, found 'wide'"},
      {"tiny_depth.yaml", "max_depth_mm: 1000.0", "max_depth_mm: 0.01", "expected 0 <= min < max"},
      {"tiny_depth.yaml", "resize_back: linear", "resize_back: cubic",
       "field 'output.resize_back': expected one of linear | nearest, found 'cubic'"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    const std::string path =
        WriteCardVariant(dir, c.fixture, {{c.from, c.to}}, "card" + std::to_string(i) + ".yaml");
    const std::string error = ErrorOf(path);
    EXPECT_THAT(error, HasSubstr(path)) << c.to;
    EXPECT_THAT(error, HasSubstr(c.expected)) << c.to;
  }
}

TEST(ModelCard, RejectsMalformedYaml) {
  const std::string path = perseus::testing::TempDir() + "/bad.yaml";
  std::ofstream(path) << "format: [unclosed\n";
  EXPECT_THAT(ErrorOf(path), HasSubstr("not a valid YAML model card"));
}

TEST(ModelCard, ReadsPrecomputedSection) {
  const std::string dir = perseus::testing::TempDir();
  const std::string path = dir + "/pre.yaml";
  std::ofstream(path) << "format: perseus-model-card-1\nname: pre\ntask: depth\n"
                         "runtime: precomputed\nmodel: depth_maps\noutput:\n  max_depth_mm: 300\n"
                         "precomputed:\n  match: timestamp\n  timestamp_tolerance_ns: 5000\n"
                         "  depth_png_scale_mm: 0.05\n";
  const ModelCard card = ReadModelCard(path);
  EXPECT_EQ(card.runtime, Runtime::kPrecomputed);
  EXPECT_EQ(card.model_path, dir + "/depth_maps");
  EXPECT_EQ(card.match, MatchBy::kTimestamp);
  EXPECT_EQ(card.timestamp_tolerance_ns, 5000);
  EXPECT_DOUBLE_EQ(card.depth_png_scale_mm, 0.05);
  EXPECT_DOUBLE_EQ(card.max_depth_mm, 300.0);
}

}  // namespace
}  // namespace perseus::models

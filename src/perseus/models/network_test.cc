#include "perseus/models/network.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "perseus/models/input_blob.h"
#include "perseus/models/test_util.h"
#include "perseus/util/check.h"

namespace perseus::models {
namespace {

using testing::CopyFixture;
using testing::Fixture;
using ::testing::HasSubstr;
using testing::MaxAbsDiff;
using testing::ReadNpy;
using testing::WriteCardVariant;

std::string LoadError(const std::string& card_path) {
  try {
    LoadNetwork(ReadModelCard(card_path));
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(NetworkOptions, DefaultsAreValid) { EXPECT_TRUE(NetworkOptions().Check()); }

TEST(InputBlob, MatchesTheTrainingScriptsPreprocessing) {
  const ModelCard card = ReadModelCard(Fixture("tiny_seg.yaml"));
  const cv::Mat blob = MakeInputBlob(cv::imread(Fixture("tiny_input.png")), card);
  const cv::Mat expected = ReadNpy(Fixture("tiny_input_blob.npy"));
  ASSERT_EQ(blob.dims, 4);
  EXPECT_EQ(blob.size[1], 3);
  EXPECT_LT(MaxAbsDiff(blob, expected), 1e-6);
}

struct Recorded {
  const char* card;
  const char* expected;
};

class RecordedOutput : public ::testing::TestWithParam<Recorded> {};

TEST_P(RecordedOutput, MatchesPyTorchWithin1e4) {
  const ModelCard card = ReadModelCard(Fixture(GetParam().card));
  if (card.runtime == Runtime::kTorchScript && !TorchScriptAvailable()) {
    GTEST_SKIP() << "built without LibTorch";
  }
  const auto net = LoadNetwork(card);
  const cv::Mat expected = ReadNpy(Fixture(GetParam().expected));
  EXPECT_EQ(net->output_shape(), std::vector<int>(expected.size.p, expected.size.p + 4));
  const cv::Mat out = net->Forward(ReadNpy(Fixture("tiny_input_blob.npy")));
  EXPECT_LT(MaxAbsDiff(out, expected), 1e-4) << net->runtime_name();
  // Run twice: no state carried between frames.
  EXPECT_LT(MaxAbsDiff(net->Forward(ReadNpy(Fixture("tiny_input_blob.npy"))), expected), 1e-4);
}

INSTANTIATE_TEST_SUITE_P(Fixtures, RecordedOutput,
                         ::testing::Values(Recorded{"tiny_seg.yaml", "tiny_seg_expected.npy"},
                                           Recorded{"tiny_depth.yaml", "tiny_depth_expected.npy"},
                                           Recorded{"tiny_seg_ts.yaml", "tiny_seg_expected.npy"},
                                           Recorded{"tiny_depth_ts.yaml",
                                                    "tiny_depth_expected.npy"}));

TEST(OnnxSignature, ReadsShapesOpsAndOpset) {
  const internal::OnnxSignature sig = internal::ReadOnnxSignature(Fixture("tiny_seg.onnx"));
  ASSERT_EQ(sig.inputs.size(), 1u);
  EXPECT_EQ(sig.inputs[0].name, "image");
  EXPECT_EQ(sig.inputs[0].dims, (std::vector<int64_t>{1, 3, 32, 32}));
  ASSERT_EQ(sig.outputs.size(), 1u);
  EXPECT_EQ(sig.outputs[0].dims, (std::vector<int64_t>{1, 3, 32, 32}));
  EXPECT_EQ(sig.opset, 11);
  EXPECT_THAT(sig.op_types, ::testing::Contains("Conv"));
  EXPECT_THAT(sig.op_types, ::testing::Contains("Concat"));
}

class BrokenModel : public ::testing::TestWithParam<const char*> {};

TEST_P(BrokenModel, InputShapeMismatchIsOneClearError) {
  const std::string card = GetParam();
  if (card.find("_ts") != std::string::npos && !TorchScriptAvailable()) GTEST_SKIP();
  const std::string dir = perseus::testing::TempDir();
  CopyFixture(card.find("_ts") != std::string::npos ? "tiny_seg.pt" : "tiny_seg.onnx", dir);
  const std::string path = WriteCardVariant(dir, card, {{"width: 32", "width: 48"}});
  const std::string error = LoadError(path);
  EXPECT_THAT(error, HasSubstr("input shape mismatch"));
  EXPECT_THAT(error, HasSubstr("1x3x32x48"));
  EXPECT_THAT(error, HasSubstr("1x3x32x32"));
}

TEST_P(BrokenModel, OutputShapeMismatchIsOneClearError) {
  const std::string card = GetParam();
  if (card.find("_ts") != std::string::npos && !TorchScriptAvailable()) GTEST_SKIP();
  const std::string dir = perseus::testing::TempDir();
  CopyFixture(card.find("_ts") != std::string::npos ? "tiny_seg.pt" : "tiny_seg.onnx", dir);
  const std::string path = WriteCardVariant(
      dir, card, {{"  resize_back", "    - {name: extra, color: [1, 2, 3]}\n  resize_back"}});
  const std::string error = LoadError(path);
  EXPECT_THAT(error, HasSubstr("output shape mismatch: the card expects 1x4xHxW (4 classes)"));
  EXPECT_THAT(error, HasSubstr("the model gives 1x3x32x32"));
}

TEST_P(BrokenModel, MissingModelFileIsOneClearError) {
  const std::string dir = perseus::testing::TempDir();
  const std::string path = WriteCardVariant(dir, GetParam(), {});
  const std::string error = LoadError(path);
  EXPECT_THAT(error, HasSubstr("field 'model'"));
  EXPECT_THAT(error, HasSubstr("does not exist"));
}

TEST_P(BrokenModel, CorruptModelFileIsOneClearError) {
  const std::string card = GetParam();
  const bool ts = card.find("_ts") != std::string::npos;
  if (ts && !TorchScriptAvailable()) GTEST_SKIP();
  const std::string dir = perseus::testing::TempDir();
  // Random bytes, and a valid model cut in half.
  auto rng = perseus::testing::TestRng();
  std::string garbage(4096, '\0');
  for (char& c : garbage) c = static_cast<char>(rng.UniformInt(0, 255));
  std::ofstream(dir + (ts ? "/tiny_seg.pt" : "/tiny_seg.onnx"), std::ios::binary) << garbage;
  const std::string path = WriteCardVariant(dir, card, {});
  EXPECT_THAT(LoadError(path), HasSubstr("corrupt")) << "random bytes";

  std::ifstream in(Fixture(ts ? "tiny_seg.pt" : "tiny_seg.onnx"), std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(dir + (ts ? "/tiny_seg.pt" : "/tiny_seg.onnx"), std::ios::binary)
      << bytes.substr(0, bytes.size() / 2);
  EXPECT_THAT(LoadError(path), HasSubstr("corrupt")) << "truncated";
}

INSTANTIATE_TEST_SUITE_P(Runtimes, BrokenModel,
                         ::testing::Values("tiny_seg.yaml", "tiny_seg_ts.yaml"));

TEST(Network, UnsupportedOperatorIsOneClearError) {
  const std::string error = LoadError(Fixture("layernorm_op.yaml"));
  EXPECT_THAT(error, HasSubstr("cannot be imported by OpenCV"));
  EXPECT_THAT(error, HasSubstr("LayerNormalization"));
  EXPECT_THAT(error, HasSubstr("opset 17"));
  EXPECT_THAT(error, HasSubstr("training/README.md"));
  EXPECT_EQ(error.find('\n'), std::string::npos) << "one line: " << error;
}

TEST(Network, ReportsItsRuntime) {
  EXPECT_STREQ(LoadNetwork(ReadModelCard(Fixture("tiny_seg.yaml")))->runtime_name(), "onnx");
  if (TorchScriptAvailable()) {
    EXPECT_STREQ(LoadNetwork(ReadModelCard(Fixture("tiny_seg_ts.yaml")))->runtime_name(),
                 "torchscript");
  }
}

}  // namespace
}  // namespace perseus::models

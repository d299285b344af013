#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "perseus/models/depth_estimator.h"
#include "perseus/models/network.h"
#include "perseus/models/overlay.h"
#include "perseus/models/segmenter.h"
#include "perseus/models/test_util.h"
#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus::models {
namespace {

using testing::Fixture;
using ::testing::HasSubstr;
using testing::ReadNpy;

bool AllFinite(const cv::Mat& m) { return cv::checkRange(m, true, nullptr, -1e30, 1e30); }

class BothRuntimes : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    if (GetParam() == "_ts" && !TorchScriptAvailable()) GTEST_SKIP() << "no LibTorch";
  }
};

TEST_P(BothRuntimes, SegmenterGivesSoftmaxOfRecordedLogits) {
  const auto seg = LoadSegmenter(Fixture("tiny_seg" + GetParam() + ".yaml"));
  const cv::Mat image = cv::imread(Fixture("tiny_input.png"));
  const Segmentation s = seg->Segment(image);
  const cv::Mat logits = ReadNpy(Fixture("tiny_seg_expected.npy"));
  ASSERT_EQ(s.probabilities.size(), 3u);
  ASSERT_EQ(s.labels.size(), image.size());
  ASSERT_EQ(s.labels.type(), CV_8U);
  int checked = 0;
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 32; ++x) {
      double z[3], sum = 0;
      int best = 0;
      for (int c = 0; c < 3; ++c) {
        z[c] = std::exp(testing::At4(logits, 0, c, y, x));
        sum += z[c];
        if (testing::At4(logits, 0, c, y, x) > testing::At4(logits, 0, best, y, x)) best = c;
      }
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(s.probabilities[c].at<float>(y, x), z[c] / sum, 1e-4);
      }
      // The arg-max may only differ where two logits tie within the tolerance.
      const int label = s.labels.at<uint8_t>(y, x);
      if (label != best) {
        EXPECT_NEAR(testing::At4(logits, 0, label, y, x), testing::At4(logits, 0, best, y, x),
                    1e-4);
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, 32 * 32);
}

TEST_P(BothRuntimes, DepthEstimatorGivesRecordedDepthInMm) {
  const auto est = LoadDepthEstimator(Fixture("tiny_depth" + GetParam() + ".yaml"));
  const cv::Mat image = cv::imread(Fixture("tiny_input.png"));
  const DepthPrediction d = est->Estimate(image);
  const cv::Mat expected = ReadNpy(Fixture("tiny_depth_expected.npy"));
  ASSERT_EQ(d.depth_mm.size(), image.size());
  EXPECT_EQ(d.num_nonfinite, 0);
  EXPECT_EQ(d.num_out_of_range, 0);
  EXPECT_EQ(cv::countNonZero(d.valid), 32 * 32);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 32; ++x) {
      EXPECT_NEAR(d.depth_mm.at<float>(y, x), testing::At4(expected, 0, 0, y, x), 1e-4);
    }
  }
}

TEST_P(BothRuntimes, OutputsComeBackInTheInputGeometry) {
  const cv::Mat image = cv::imread(Fixture("tiny_input.png"));
  cv::Mat big;
  cv::resize(image, big, {80, 56});
  const Segmentation s = LoadSegmenter(Fixture("tiny_seg" + GetParam() + ".yaml"))->Segment(big);
  EXPECT_EQ(s.labels.size(), big.size());
  EXPECT_EQ(s.probabilities[2].size(), big.size());
  cv::Mat sum = s.probabilities[0] + s.probabilities[1] + s.probabilities[2];
  double lo, hi;
  cv::minMaxLoc(sum, &lo, &hi);
  EXPECT_NEAR(lo, 1.0, 1e-4);
  EXPECT_NEAR(hi, 1.0, 1e-4);
  const DepthPrediction d =
      LoadDepthEstimator(Fixture("tiny_depth" + GetParam() + ".yaml"))->Estimate(big);
  EXPECT_EQ(d.depth_mm.size(), big.size());
  EXPECT_EQ(cv::countNonZero(d.valid), 80 * 56);
}

// input.mirror_average: the frame's depth and the mirrored depth of its mirror image, averaged
// in inverse depth — so the result for a mirror image is the mirror of the result.
TEST(DepthEstimator, MirrorAverageIsTheMeanInverseDepthOfTheFrameAndItsMirror) {
  const std::string dir = perseus::testing::TempDir();
  testing::CopyFixture("tiny_depth.onnx", dir);
  const std::string card = testing::WriteCardVariant(
      dir, "tiny_depth.yaml", {{"resize: area", "resize: area\n  mirror_average: true"}});
  ASSERT_TRUE(ReadModelCard(card).mirror_average);
  const cv::Mat image = cv::imread(Fixture("tiny_input.png"));
  cv::Mat mirror;
  cv::flip(image, mirror, 1);
  const auto plain = LoadDepthEstimator(Fixture("tiny_depth.yaml"));
  const cv::Mat a = plain->Estimate(image).depth_mm;
  cv::Mat b = plain->Estimate(mirror).depth_mm;
  cv::flip(b, b, 1);
  ASSERT_GT(testing::MaxAbsDiff(a, b), 1e-3) << "the fixture must not be mirror-symmetric";

  const auto averaged = LoadDepthEstimator(card);
  const DepthPrediction d = averaged->Estimate(image);
  EXPECT_EQ(cv::countNonZero(d.valid), 32 * 32);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 32; ++x) {
      const float expected = 2.0f / (1.0f / a.at<float>(y, x) + 1.0f / b.at<float>(y, x));
      EXPECT_NEAR(d.depth_mm.at<float>(y, x), expected, 1e-4);
    }
  }
  cv::Mat of_mirror = averaged->Estimate(mirror).depth_mm;
  cv::flip(of_mirror, of_mirror, 1);
  EXPECT_LT(testing::MaxAbsDiff(of_mirror, d.depth_mm), 1e-4);
}

TEST(ModelCard, MirrorAverageIsForDepthModelsOnly) {
  const std::string dir = perseus::testing::TempDir();
  const std::string card = testing::WriteCardVariant(
      dir, "tiny_seg.yaml", {{"resize: area", "resize: area\n  mirror_average: true"}});
  EXPECT_THAT([&] { ReadModelCard(card); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("'input.mirror_average'")));
}

INSTANTIATE_TEST_SUITE_P(Runtimes, BothRuntimes, ::testing::Values("", "_ts"));

TEST(Factory, RejectsACardOfTheOtherTask) {
  EXPECT_THAT(
      [] { LoadDepthEstimator(Fixture("tiny_seg.yaml")); },
      ::testing::ThrowsMessage<InputError>(HasSubstr("expected depth for a depth estimator")));
  EXPECT_THAT(
      [] { LoadSegmenter(Fixture("tiny_depth.yaml")); },
      ::testing::ThrowsMessage<InputError>(HasSubstr("expected segmentation for a segmenter")));
}

TEST(Factory, RejectsABadThreadCount) {
  ModelOptions options;
  options.num_threads = 0;
  EXPECT_FALSE(options.Check());
  EXPECT_THROW(LoadSegmenter(Fixture("tiny_seg.yaml"), options), InputError);
}

ModelCard DepthCard(OutputKind kind, double scale = 1.0, double shift = 0.0) {
  ModelCard card;
  card.task = Task::kDepth;
  card.runtime = Runtime::kOnnx;
  card.input_width = card.input_height = 4;
  card.output_kind = kind;
  card.depth_scale = scale;
  card.depth_shift = shift;
  card.min_depth_mm = 1.0;
  card.max_depth_mm = 500.0;
  return card;
}

TEST(DepthFromOutput, MasksAndCountsNonFiniteValuesAndNeverPassesThemOn) {
  cv::Mat raw(4, 4, CV_32F, cv::Scalar(20.0f));
  raw.at<float>(0, 0) = std::numeric_limits<float>::quiet_NaN();
  raw.at<float>(1, 2) = std::numeric_limits<float>::infinity();
  raw.at<float>(3, 3) = -std::numeric_limits<float>::infinity();
  raw.at<float>(2, 1) = 900.0f;  // beyond max_depth_mm
  raw.at<float>(2, 2) = 0.5f;    // below min_depth_mm
  const ModelCard card = DepthCard(OutputKind::kDepthMm);
  for (const cv::Size size : {cv::Size(4, 4), cv::Size(13, 9)}) {
    for (const Interpolation back : {Interpolation::kLinear, Interpolation::kNearest}) {
      ModelCard c = card;
      c.resize_back = back;
      const DepthPrediction d = DepthFromOutput(raw, c, size);
      EXPECT_EQ(d.num_nonfinite, 3);
      EXPECT_EQ(d.num_out_of_range, 2);
      ASSERT_EQ(d.depth_mm.size(), size);
      EXPECT_TRUE(AllFinite(d.depth_mm));
      // Valid pixels hold in-range depth; invalid ones hold 0.
      for (int y = 0; y < size.height; ++y) {
        for (int x = 0; x < size.width; ++x) {
          const float v = d.depth_mm.at<float>(y, x);
          if (d.valid.at<uint8_t>(y, x)) {
            EXPECT_NEAR(v, 20.0f, 1e-3);
          } else {
            EXPECT_EQ(v, 0.0f);
          }
        }
      }
      if (size == raw.size()) {
        EXPECT_EQ(cv::countNonZero(d.valid), 16 - 5);
        EXPECT_EQ(d.valid.at<uint8_t>(0, 0), 0);
        EXPECT_EQ(d.valid.at<uint8_t>(1, 2), 0);
      }
    }
  }
}

TEST(DepthFromOutput, ConvertsEachOutputKindToMillimetres) {
  const cv::Mat raw(1, 1, CV_32F, cv::Scalar(0.05f));
  const cv::Size one(1, 1);
  EXPECT_NEAR(DepthFromOutput(raw, DepthCard(OutputKind::kDepthM), one).depth_mm.at<float>(0, 0),
              50.0f, 1e-4);
  EXPECT_NEAR(
      DepthFromOutput(raw, DepthCard(OutputKind::kInverseDepth, 2.0), one).depth_mm.at<float>(0, 0),
      40.0f, 1e-3);
  EXPECT_NEAR(DepthFromOutput(raw, DepthCard(OutputKind::kRelative, 200.0, 10.0), one)
                  .depth_mm.at<float>(0, 0),
              20.0f, 1e-4);
  // Inverse depth 0 is infinitely far: counted as non-finite, not passed on.
  const DepthPrediction d = DepthFromOutput(cv::Mat(1, 1, CV_32F, cv::Scalar(0.0f)),
                                            DepthCard(OutputKind::kInverseDepth, 2.0), one);
  EXPECT_EQ(d.num_nonfinite, 1);
  EXPECT_EQ(d.depth_mm.at<float>(0, 0), 0.0f);
  EXPECT_EQ(d.valid.at<uint8_t>(0, 0), 0);
}

TEST(SegmentationFromOutput, NearestResizeBackKeepsLabelsBlocky) {
  ModelCard card = ReadModelCard(Fixture("tiny_seg.yaml"));
  card.resize_back = Interpolation::kNearest;
  const int shape[] = {1, 3, 2, 2};
  cv::Mat out(4, shape, CV_32F, cv::Scalar(0));
  testing::At4(out, 0, 1, 0, 0) = 5.0f;  // top-left → class 1
  testing::At4(out, 0, 2, 1, 1) = 5.0f;  // bottom-right → class 2
  const Segmentation s = SegmentationFromOutput(out, card, {4, 4});
  EXPECT_EQ(s.labels.at<uint8_t>(0, 0), 1);
  EXPECT_EQ(s.labels.at<uint8_t>(1, 1), 1);
  EXPECT_EQ(s.labels.at<uint8_t>(3, 3), 2);
  EXPECT_EQ(s.labels.at<uint8_t>(0, 3), 0);
}

TEST(Overlay, UsesTheCardsClassColours) {
  const ModelCard card = ReadModelCard(Fixture("tiny_seg.yaml"));
  cv::Mat labels(8, 8, CV_8U, cv::Scalar(0));
  labels(cv::Rect(0, 0, 4, 8)).setTo(1);
  const cv::Mat colour = ColorizeLabels(labels, card.classes);
  EXPECT_EQ(colour.at<cv::Vec3b>(2, 2), cv::Vec3b(64, 64, 255));  // BGR of RGB [255, 64, 64]
  EXPECT_EQ(colour.at<cv::Vec3b>(2, 6), cv::Vec3b(0, 0, 0));
  const cv::Mat image(8, 8, CV_8UC3, cv::Scalar(100, 100, 100));
  const cv::Mat over = OverlayLabels(image, labels, card.classes, 0.5);
  EXPECT_EQ(over.at<cv::Vec3b>(4, 7), cv::Vec3b(100, 100, 100));  // background untouched
  EXPECT_NE(over.at<cv::Vec3b>(4, 1), cv::Vec3b(100, 100, 100));
  cv::Mat depth(8, 8, CV_32F, cv::Scalar(10.0f)), valid(8, 8, CV_8U, cv::Scalar(255));
  valid.at<uint8_t>(0, 0) = 0;
  const cv::Mat dc = ColorizeDepth(depth, valid, 5.0, 50.0);
  EXPECT_EQ(dc.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0));
  EXPECT_NE(dc.at<cv::Vec3b>(1, 1), cv::Vec3b(0, 0, 0));
}

}  // namespace
}  // namespace perseus::models

namespace perseus::models {
namespace {

// The committed demo models (models/): their cards validate against the real models, and they
// give sane outputs on a frame (shape, classes in range, depth finite and positive).
class DemoModel : public ::testing::TestWithParam<std::string> {};

TEST_P(DemoModel, LoadsAndRunsOnAPreprocessedSizeFrame) {
  const std::string path = perseus::testing::SourceDir() + "/models/" + GetParam();
  const ModelCard card = ReadModelCard(path);
  if (card.runtime == Runtime::kTorchScript && !TorchScriptAvailable()) GTEST_SKIP();
  cv::Mat frame(384, 384, CV_8UC3);
  cv::randu(frame, 0, 255);
  if (card.task == Task::kSegmentation) {
    const Segmentation s = CreateSegmenter(card)->Segment(frame);
    EXPECT_EQ(s.labels.size(), frame.size());
    double max_label = 0;
    cv::minMaxLoc(s.labels, nullptr, &max_label);
    EXPECT_LT(max_label, card.classes.size());
  } else {
    const DepthPrediction d = CreateDepthEstimator(card)->Estimate(frame);
    EXPECT_EQ(d.depth_mm.size(), frame.size());
    EXPECT_TRUE(AllFinite(d.depth_mm));
    EXPECT_GT(cv::countNonZero(d.valid), 0);
  }
}

INSTANTIATE_TEST_SUITE_P(Committed, DemoModel,
                         ::testing::Values("perseus_seg_cao.yaml", "perseus_seg_cao_ts.yaml",
                                           "perseus_seg_bph.yaml", "perseus_seg_bph_ts.yaml",
                                           "perseus_depth.yaml", "perseus_depth_ts.yaml",
                                           "perseus_depth_water.yaml",
                                           "perseus_depth_water_ts.yaml"));

}  // namespace
}  // namespace perseus::models

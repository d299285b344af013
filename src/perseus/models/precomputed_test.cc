#include "perseus/models/precomputed.h"

#include <filesystem>
#include <fstream>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus::models {
namespace {

using ::testing::HasSubstr;

std::string WriteCard(const std::string& dir, const std::string& task, const std::string& match,
                      const std::string& extra = "") {
  const std::string path = dir + "/card.yaml";
  std::ofstream f(path);
  f << "format: perseus-model-card-1\nname: pre\ntask: " << task
    << "\nruntime: precomputed\nmodel: results\noutput:\n";
  if (task == "segmentation") {
    f << "  classes:\n    - {name: background, color: [0, 0, 0]}\n"
         "    - {name: tumour, color: [255, 0, 0]}\n    - {name: lobe, color: [0, 255, 0]}\n";
  } else {
    f << "  min_depth_mm: 1\n  max_depth_mm: 200\n";
  }
  f << "precomputed:\n  match: " << match << "\n  timestamp_tolerance_ns: 100\n" << extra;
  return path;
}

cv::Mat Mask(int label) {
  cv::Mat m(6, 8, CV_8U, cv::Scalar(0));
  m(cv::Rect(0, 0, 4, 6)).setTo(label);
  return m;
}

TEST(Precomputed, MasksMatchedByIndexInNaturalOrder) {
  const std::string dir = perseus::testing::TempDir();
  std::filesystem::create_directories(dir + "/results");
  // frame2 < frame10 in natural order; a stray text file is ignored.
  cv::imwrite(dir + "/results/frame2.png", Mask(1));
  cv::imwrite(dir + "/results/frame10.png", Mask(2));
  std::ofstream(dir + "/results/notes.txt") << "x";
  const auto seg = CreateSegmenter(ReadModelCard(WriteCard(dir, "segmentation", "index")));
  const cv::Mat image(6, 8, CV_8UC3, cv::Scalar(1, 2, 3));
  Segmentation s = seg->Segment(image, {0, -1});
  EXPECT_EQ(s.labels.at<uint8_t>(0, 0), 1);
  EXPECT_EQ(s.labels.at<uint8_t>(0, 7), 0);
  ASSERT_EQ(s.probabilities.size(), 3u);
  EXPECT_EQ(s.probabilities[1].at<float>(0, 0), 1.0f);
  EXPECT_EQ(s.probabilities[0].at<float>(0, 0), 0.0f);
  s = seg->Segment(image, {1, -1});
  EXPECT_EQ(s.labels.at<uint8_t>(0, 0), 2);
  // Resized to the frame's geometry with nearest neighbour.
  const cv::Mat big(12, 16, CV_8UC3, cv::Scalar(0));
  s = seg->Segment(big, {1, -1});
  EXPECT_EQ(s.labels.size(), big.size());
  EXPECT_EQ(s.labels.at<uint8_t>(11, 7), 2);
  EXPECT_EQ(s.labels.at<uint8_t>(11, 8), 0);
  EXPECT_THAT(
      [&] {
        seg->Segment(image, {2, -1});
      },
      ::testing::ThrowsMessage<InputError>(HasSubstr("no precomputed result for frame 2")));
  EXPECT_THAT([&] { seg->Segment(image, {}); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("need the frame index")));
}

TEST(Precomputed, MasksMatchedByNearestTimestampWithinTolerance) {
  const std::string dir = perseus::testing::TempDir();
  std::filesystem::create_directories(dir + "/results");
  cv::imwrite(dir + "/results/1000.png", Mask(1));
  cv::imwrite(dir + "/results/2000.png", Mask(2));
  const auto seg = CreateSegmenter(ReadModelCard(WriteCard(dir, "segmentation", "timestamp")));
  const cv::Mat image(6, 8, CV_8UC3, cv::Scalar(0));
  EXPECT_EQ(seg->Segment(image, {-1, 1040}).labels.at<uint8_t>(0, 0), 1);
  EXPECT_EQ(seg->Segment(image, {-1, 1950}).labels.at<uint8_t>(0, 0), 2);
  EXPECT_THAT(
      [&] {
        seg->Segment(image, {-1, 1500});
      },
      ::testing::ThrowsMessage<InputError>(HasSubstr("no precomputed result within 100")));
}

TEST(Precomputed, RejectsLabelsBeyondTheCardsClasses) {
  const std::string dir = perseus::testing::TempDir();
  std::filesystem::create_directories(dir + "/results");
  cv::imwrite(dir + "/results/0.png", Mask(7));
  const auto seg = CreateSegmenter(ReadModelCard(WriteCard(dir, "segmentation", "index")));
  EXPECT_THAT(
      [&] {
        seg->Segment(cv::Mat(6, 8, CV_8UC3), {0, -1});
      },
      ::testing::ThrowsMessage<InputError>(HasSubstr("label 7 found")));
}

TEST(Precomputed, TimestampFolderNeedsIntegerNames) {
  const std::string dir = perseus::testing::TempDir();
  std::filesystem::create_directories(dir + "/results");
  cv::imwrite(dir + "/results/frame.png", Mask(1));
  EXPECT_THAT([&] { CreateSegmenter(ReadModelCard(WriteCard(dir, "segmentation", "timestamp"))); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("is not named <t_ns>.<ext>")));
}

TEST(Precomputed, MissingFolderIsOneClearError) {
  const std::string dir = perseus::testing::TempDir();
  EXPECT_THAT([&] { CreateSegmenter(ReadModelCard(WriteCard(dir, "segmentation", "index"))); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("does not exist")));
}

TEST(Precomputed, DepthFromScaled16BitPngAndFloatTiffWithNonFiniteMasked) {
  const std::string dir = perseus::testing::TempDir();
  std::filesystem::create_directories(dir + "/results");
  cv::Mat png(4, 4, CV_16U, cv::Scalar(500));  // 500 * 0.1 mm = 50 mm
  png.at<uint16_t>(0, 0) = 0;                  // no data
  cv::imwrite(dir + "/results/000000.png", png);
  cv::Mat tiff(4, 4, CV_32F, cv::Scalar(42.5f));
  tiff.at<float>(1, 1) = std::numeric_limits<float>::quiet_NaN();
  tiff.at<float>(2, 2) = std::numeric_limits<float>::infinity();
  ASSERT_TRUE(cv::imwrite(dir + "/results/000001.tiff", tiff));
  const auto est = CreateDepthEstimator(
      ReadModelCard(WriteCard(dir, "depth", "index", "  depth_png_scale_mm: 0.1\n")));
  const cv::Mat image(4, 4, CV_8UC3, cv::Scalar(0));
  DepthPrediction d = est->Estimate(image, {0, -1});
  EXPECT_NEAR(d.depth_mm.at<float>(3, 3), 50.0f, 1e-4);
  EXPECT_EQ(d.valid.at<uint8_t>(0, 0), 0);
  EXPECT_EQ(d.num_out_of_range, 1);
  d = est->Estimate(image, {1, -1});
  EXPECT_EQ(d.num_nonfinite, 2);
  EXPECT_EQ(cv::countNonZero(d.valid), 14);
  EXPECT_EQ(d.depth_mm.at<float>(1, 1), 0.0f);
  EXPECT_EQ(d.depth_mm.at<float>(2, 2), 0.0f);
  EXPECT_NEAR(d.depth_mm.at<float>(0, 0), 42.5f, 1e-5);
}

}  // namespace
}  // namespace perseus::models

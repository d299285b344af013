#include "perseus/io/dataset.h"

#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// A small dataset folder as the simulator writes it.
std::string MakeDataset(int frames, bool png16_depth) {
  const std::string dir = testing::TempDir() + (png16_depth ? "/ds16" : "/ds");
  for (const char* sub : {"rgb", "depth", "mask", "calib"}) fs::create_directories(dir + "/" + sub);
  std::vector<int64_t> t;
  for (int i = 0; i < frames; ++i) {
    const std::string stem = fmt::format("{:06d}", i);
    cv::imwrite(dir + "/rgb/" + stem + ".png", cv::Mat(24, 32, CV_8UC3, cv::Scalar::all(i)));
    cv::Mat depth(24, 32, CV_32F, cv::Scalar(10.0f + i));
    depth.at<float>(0, 0) = 0.0f;  // invalid
    if (png16_depth) {
      cv::Mat d16;
      depth.convertTo(d16, CV_16U, 1.0 / 0.01);
      cv::imwrite(dir + "/depth/" + stem + ".png", d16);
    } else {
      cv::imwrite(dir + "/depth/" + stem + ".tiff", depth);
    }
    if (i != 1) {  // frame 1 has no mask
      cv::imwrite(dir + "/mask/" + stem + ".png", cv::Mat(24, 32, CV_8U, cv::Scalar(i % 3)));
    }
    t.push_back(5'000'000'000LL + i * 40'000'000LL);
  }
  WriteTimestamps(dir + "/timestamps.txt", t);
  for (int i : {2, 10, 1}) {
    cv::imwrite(fmt::format("{}/calib/board{}.png", dir, i), cv::Mat(24, 32, CV_8UC3));
  }
  std::ofstream(dir + "/meta.yaml") << "generator: test\nfps: 25\nimage_width: 32\n"
                                       "image_height: 24\ndepth_scale_mm: "
                                    << (png16_depth ? "0.01" : "1.0")
                                    << "\ncalibration_board:\n  inner_corners_cols: 9\n"
                                       "  inner_corners_rows: 6\n  square_mm: 1.5\n"
                                       "rendering:\n  aperture_radius_px: 11.5\n";
  return dir;
}

TEST(Dataset, ReadsEverythingTheSimulatorWrites) {
  for (bool png16 : {false, true}) {
    const std::string dir = MakeDataset(4, png16);
    ASSERT_TRUE(Dataset::IsDataset(dir));
    const Dataset ds = Dataset::Open(dir);
    EXPECT_EQ(ds.rgb_files().size(), 4u);
    EXPECT_EQ(ds.timestamps().size(), 4u);
    EXPECT_EQ(ds.timestamps()[2], 5'080'000'000LL);
    EXPECT_EQ(ds.meta().fps, 25.0);
    EXPECT_EQ(ds.meta().image_width, 32);
    EXPECT_EQ(ds.meta().board_cols, 9);
    EXPECT_EQ(ds.meta().board_rows, 6);
    EXPECT_EQ(ds.meta().board_square_mm, 1.5);
    EXPECT_EQ(ds.meta().aperture_radius_px, 11.5);
    ASSERT_TRUE(ds.has_depth());
    const cv::Mat d = ds.ReadDepth(3);
    ASSERT_EQ(d.type(), CV_32F);
    EXPECT_NEAR(d.at<float>(5, 5), 13.0f, 1e-4);
    EXPECT_EQ(d.at<float>(0, 0), 0.0f);
    ASSERT_TRUE(ds.has_masks());
    EXPECT_EQ(ds.ReadMask(2).at<uint8_t>(3, 3), 2);
    EXPECT_TRUE(ds.ReadMask(1).empty());  // matched by stem: frame 1 has none
    EXPECT_TRUE(ds.ReadDepth(99).empty());
    const std::vector<std::string> calib = ds.CalibImages();
    ASSERT_EQ(calib.size(), 3u);
    EXPECT_EQ(fs::path(calib[0]).filename(), "board1.png");
    EXPECT_EQ(fs::path(calib[2]).filename(), "board10.png");
    EXPECT_EQ(ds.camera_path(), dir + "/camera.yaml");
    EXPECT_FALSE(ds.Has("camera.yaml"));
  }
}

TEST(Dataset, ClearErrors) {
  const std::string dir = MakeDataset(3, false);
  // One timestamp too few.
  WriteTimestamps(dir + "/timestamps.txt", {1, 2});
  EXPECT_THAT(ErrorOf([&] { Dataset::Open(dir); }),
              HasSubstr("timestamps.txt: 2 timestamps but 3 images in rgb/"));
  // Times that go backwards, and garbage.
  WriteTimestamps(dir + "/timestamps.txt", {1, 3, 2});
  EXPECT_THAT(ErrorOf([&] { Dataset::Open(dir); }), HasSubstr("line 3: times must increase"));
  std::ofstream(dir + "/timestamps.txt") << "# t_ns\n100\nabc\n";
  EXPECT_THAT(ErrorOf([&] { Dataset::Open(dir); }),
              HasSubstr("line 3: expected a time (integer t_ns, or seconds), found 'abc'"));
  // Seconds are accepted.
  std::ofstream(dir + "/timestamps.txt") << "0.5\n0.54\n0.58\n";
  EXPECT_EQ(Dataset::Open(dir).timestamps()[1], 540'000'000LL);
  // A broken meta.yaml.
  std::ofstream(dir + "/meta.yaml") << "fps: [unclosed\n";
  EXPECT_THAT(ErrorOf([&] { Dataset::Open(dir); }),
              HasSubstr("meta.yaml: not a valid YAML dataset description"));
  std::ofstream(dir + "/meta.yaml") << "fps: fast\n";
  EXPECT_THAT(ErrorOf([&] { Dataset::Open(dir); }),
              HasSubstr("meta.yaml: field 'fps' must be a number, found 'fast'"));
  // Neither frames nor video.
  const std::string none = testing::TempDir() + "/none";
  fs::create_directories(none);
  std::ofstream(none + "/meta.yaml") << "fps: 30\n";
  EXPECT_FALSE(Dataset::IsDataset(none));
  EXPECT_THAT(ErrorOf([&] { Dataset::Open(none); }), HasSubstr("expected rgb/ with images"));
}

}  // namespace
}  // namespace perseus

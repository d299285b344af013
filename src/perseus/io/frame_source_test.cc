#include "perseus/io/frame_source.h"

#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "perseus/io/dataset.h"
#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A frame whose grey level encodes its number.
cv::Mat NumberedFrame(int i, cv::Size size = {64, 48}) {
  return cv::Mat(size, CV_8UC3, cv::Scalar::all(10 + 20 * i));
}
int FrameNumber(const cv::Mat& img) {
  return static_cast<int>(std::lround((cv::mean(img)[1] - 10) / 20.0));
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(FrameSource, DefaultOptionsAreValid) {
  EXPECT_TRUE(FrameSourceOptions{}.Check());
  FrameSourceOptions o;
  o.every = 0;
  EXPECT_THROW(o.Check(), InputError);
}

TEST(FrameSource, ImageFolderInNaturalOrderWithSampling) {
  const std::string dir = testing::TempDir() + "/frames";
  fs::create_directories(dir);
  // Written out of order; names that sort differently as text and as numbers.
  for (int i : {10, 2, 1, 0, 11, 3}) {
    ASSERT_TRUE(cv::imwrite(fmt::format("{}/img{}.png", dir, i), NumberedFrame(i % 10)));
  }
  std::ofstream(dir + "/notes.txt") << "not an image";
  std::unique_ptr<FrameSource> src = CreateFrameSource(dir);
  EXPECT_EQ(src->kind(), FrameSourceKind::kImageFolder);
  EXPECT_EQ(src->num_frames(), 6);
  EXPECT_EQ(src->frame_size(), cv::Size(64, 48));
  std::vector<std::string> names;
  Frame f;
  while (src->Next(&f)) {
    names.push_back(f.name);
    EXPECT_EQ(f.t_ns, static_cast<int64_t>(std::llround(f.index * 1e9 / 30.0)));
    EXPECT_EQ(f.image.type(), CV_8UC3);
  }
  EXPECT_EQ(names, (std::vector<std::string>{"img0.png", "img1.png", "img2.png", "img3.png",
                                             "img10.png", "img11.png"}));

  FrameSourceOptions o;
  o.every = 2;
  o.start = 1;
  o.fps = 10;
  src = CreateFrameSource(dir, o);
  std::vector<int64_t> idx;
  while (src->Next(&f)) {
    idx.push_back(f.index);
    EXPECT_EQ(f.t_ns, f.index * 100'000'000);
  }
  EXPECT_EQ(idx, (std::vector<int64_t>{1, 3, 5}));
  o = {};
  o.max_frames = 2;
  src = CreateFrameSource(dir, o);
  int n = 0;
  while (src->Next(&f)) ++n;
  EXPECT_EQ(n, 2);
}

TEST(FrameSource, ClearErrorsForBadFolders) {
  const std::string empty = testing::TempDir() + "/empty";
  fs::create_directories(empty);
  std::ofstream(empty + "/readme.txt") << "x";
  EXPECT_THAT(ErrorOf([&] { CreateFrameSource(empty); }), HasSubstr("no images"));

  EXPECT_THAT(ErrorOf([&] { CreateFrameSource(empty + "/nothing_here"); }),
              HasSubstr("does not exist"));

  const std::string mixed = testing::TempDir() + "/mixed";
  fs::create_directories(mixed);
  cv::imwrite(mixed + "/a1.png", NumberedFrame(1));
  cv::imwrite(mixed + "/a2.png", NumberedFrame(2, {80, 60}));
  std::unique_ptr<FrameSource> src = CreateFrameSource(mixed);
  Frame f;
  ASSERT_TRUE(src->Next(&f));
  EXPECT_THAT(ErrorOf([&] { src->Next(&f); }),
              HasSubstr("a2.png: frame is 80x60 but the first frame (a1.png) is 64x48"));

  const std::string broken = testing::TempDir() + "/broken";
  fs::create_directories(broken);
  cv::imwrite(broken + "/a1.png", NumberedFrame(1));
  std::ofstream(broken + "/a2.png") << "this is not a PNG";
  src = CreateFrameSource(broken);
  ASSERT_TRUE(src->Next(&f));
  EXPECT_THAT(ErrorOf([&] { src->Next(&f); }), HasSubstr("a2.png: cannot be read as an image"));
}

std::string WriteVideo(const std::string& path, int frames, double fps) {
  cv::VideoWriter w(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps,
                    cv::Size(64, 48));
  EXPECT_TRUE(w.isOpened()) << path;
  for (int i = 0; i < frames; ++i) w.write(NumberedFrame(i));
  w.release();
  return path;
}

TEST(FrameSource, VideoWithContainerTimesAndSampling) {
  const std::string path = WriteVideo(testing::TempDir() + "/clip.avi", 10, 25.0);
  std::unique_ptr<FrameSource> src = CreateFrameSource(path);
  EXPECT_EQ(src->kind(), FrameSourceKind::kVideo);
  EXPECT_NEAR(src->fps(), 25.0, 1e-6);
  EXPECT_EQ(src->frame_size(), cv::Size(64, 48));
  Frame f;
  int n = 0;
  while (src->Next(&f)) {
    EXPECT_EQ(f.index, n);
    EXPECT_EQ(FrameNumber(f.image), n);
    EXPECT_NEAR(f.t_ns * 1e-6, n * 40.0, 0.5) << n;
    ++n;
  }
  EXPECT_EQ(n, 10);

  FrameSourceOptions o;
  o.every = 3;
  src = CreateFrameSource(path, o);
  std::vector<int> seen;
  while (src->Next(&f)) {
    seen.push_back(FrameNumber(f.image));
    EXPECT_EQ(FrameNumber(f.image), f.index);
    EXPECT_NEAR(f.t_ns * 1e-6, f.index * 40.0, 0.5);
  }
  EXPECT_EQ(seen, (std::vector<int>{0, 3, 6, 9}));
}

TEST(FrameSource, ClearErrorsForBadVideosAndCameras) {
  const std::string bad = testing::TempDir() + "/bad.mp4";
  std::ofstream(bad) << "definitely not a video";
  const std::string e = ErrorOf([&] { CreateFrameSource(bad); });
  EXPECT_THAT(e, HasSubstr("bad.mp4"));
  EXPECT_THAT(e, ::testing::AnyOf(HasSubstr("cannot be opened as a video"),
                                  HasSubstr("no frame could be decoded")));
  EXPECT_THAT(ErrorOf([&] { CreateFrameSource("/dev/video97"); }),
              HasSubstr("camera /dev/video97: cannot be opened"));
}

TEST(FrameSource, DatasetFolderUsesItsTimestamps) {
  const std::string dir = testing::TempDir() + "/ds";
  fs::create_directories(dir + "/rgb");
  std::vector<int64_t> t;
  for (int i = 0; i < 5; ++i) {
    cv::imwrite(fmt::format("{}/rgb/{:06d}.png", dir, i), NumberedFrame(i));
    t.push_back(1'000'000'000 + i * 33'333'333LL + (i == 3 ? 5'000'000 : 0));
  }
  WriteTimestamps(dir + "/timestamps.txt", t);
  std::ofstream(dir + "/meta.yaml") << "fps: 30\n";
  std::unique_ptr<FrameSource> src = CreateFrameSource(dir);
  EXPECT_EQ(src->kind(), FrameSourceKind::kDataset);
  Frame f;
  int n = 0;
  while (src->Next(&f)) {
    EXPECT_EQ(f.t_ns, t[n]);
    EXPECT_EQ(FrameNumber(f.image), n);
    ++n;
  }
  EXPECT_EQ(n, 5);

  // A calibration of another size is a clear error.
  const FisheyeCamera cam(320, 320, 100, 100, 160, 160, Eigen::Vector4d::Zero());
  src = CreateFrameSource(dir);
  EXPECT_THAT(
      ErrorOf([&] { CheckCameraMatchesFrames(cam, "camera.yaml", *src); }),
      HasSubstr("camera.yaml: the calibration is 320x320 but the frames are 64x48 (dataset"));
  const FisheyeCamera ok(64, 48, 30, 30, 32, 24, Eigen::Vector4d::Zero());
  EXPECT_NO_THROW(CheckCameraMatchesFrames(ok, "camera.yaml", *src));
}

}  // namespace
}  // namespace perseus

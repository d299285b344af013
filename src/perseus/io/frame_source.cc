#include "perseus/io/frame_source.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <regex>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "perseus/io/dataset.h"
#include "perseus/util/check.h"

namespace perseus {
namespace fs = std::filesystem;
namespace {

constexpr double kDefaultFps = 30.0;

int64_t TimeFromIndex(int64_t index, double fps) {
  return static_cast<int64_t>(std::llround(index * 1e9 / fps));
}

// Sampling (start, every, max_frames) and the same-size check, over a source of raw frames.
class SourceBase : public FrameSource {
 public:
  explicit SourceBase(const FrameSourceOptions& o) : options_(o) { options_.Check(); }

  bool Next(Frame* frame) override {
    if (options_.max_frames >= 0 && returned_ >= options_.max_frames) return false;
    for (;;) {
      const int64_t index = raw_index_;
      const bool wanted = index >= options_.start && (index - options_.start) % options_.every == 0;
      Frame f;
      if (!ReadRaw(index, wanted, &f)) return false;
      ++raw_index_;
      if (!wanted) continue;
      f.index = index;
      if (f.image.size() != frame_size()) {
        PERSEUS_THROW_INPUT("{}: frame is {}x{} but the first frame ({}) is {}x{}", f.name,
                            f.image.cols, f.image.rows, first_name_, frame_size().width,
                            frame_size().height);
      }
      ++returned_;
      *frame = std::move(f);
      return true;
    }
  }

 protected:
  // Reads the raw frame `index` (decoding it only if `decode`); false at the end.
  virtual bool ReadRaw(int64_t index, bool decode, Frame* frame) = 0;
  double FallbackFps() const { return options_.fps > 0 ? options_.fps : kDefaultFps; }

  FrameSourceOptions options_;
  std::string first_name_;

 private:
  int64_t raw_index_ = 0;
  int64_t returned_ = 0;
};

class ImageFolderSource : public SourceBase {
 public:
  ImageFolderSource(std::string where, std::vector<std::string> files,
                    std::vector<int64_t> timestamps, double fps, FrameSourceKind kind,
                    const FrameSourceOptions& o)
      : SourceBase(o),
        where_(std::move(where)),
        files_(std::move(files)),
        timestamps_(std::move(timestamps)),
        fps_(fps),
        kind_(kind) {
    PERSEUS_CHECK(!files_.empty(), "{}: no images (png, jpg, bmp, tif) found", where_);
    const cv::Mat first = Read(files_.front());
    size_ = first.size();
    first_name_ = fs::path(files_.front()).filename().string();
  }

  FrameSourceKind kind() const override { return kind_; }
  std::string description() const override {
    return fmt::format("{} {}: {} images, {}x{}{}",
                       kind_ == FrameSourceKind::kDataset ? "dataset" : "image folder", where_,
                       files_.size(), size_.width, size_.height,
                       timestamps_.empty() ? "" : ", with timestamps");
  }
  cv::Size frame_size() const override { return size_; }
  int64_t num_frames() const override { return static_cast<int64_t>(files_.size()); }
  double fps() const override { return fps_; }

 protected:
  bool ReadRaw(int64_t index, bool decode, Frame* f) override {
    if (index >= static_cast<int64_t>(files_.size())) return false;
    f->name = fs::path(files_[index]).filename().string();
    f->t_ns = index < static_cast<int64_t>(timestamps_.size())
                  ? timestamps_[index]
                  : TimeFromIndex(index, fps_ > 0 ? fps_ : FallbackFps());
    if (decode) f->image = Read(files_[index]);
    return true;
  }

 private:
  static cv::Mat Read(const std::string& path) {
    cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
    PERSEUS_CHECK(!img.empty(), "{}: cannot be read as an image", path);
    return img;
  }

  std::string where_;
  std::vector<std::string> files_;
  std::vector<int64_t> timestamps_;
  double fps_;
  FrameSourceKind kind_;
  cv::Size size_;
};

class VideoSource : public SourceBase {
 public:
  VideoSource(const std::string& path, std::vector<int64_t> timestamps, FrameSourceKind kind,
              const FrameSourceOptions& o)
      : SourceBase(o), path_(path), timestamps_(std::move(timestamps)), kind_(kind) {
    if (!cap_.open(path, cv::CAP_FFMPEG) || !cap_.isOpened()) {
      PERSEUS_THROW_INPUT("{}: cannot be opened as a video (FFmpeg)", path);
    }
    fps_ = cap_.get(cv::CAP_PROP_FPS);
    if (!(fps_ > 0 && fps_ < 10000)) fps_ = 0;
    count_ = static_cast<int64_t>(cap_.get(cv::CAP_PROP_FRAME_COUNT));
    if (count_ <= 0) count_ = -1;
    // Decode the first frame now: its size, and a clear error if nothing decodes.
    PERSEUS_CHECK(cap_.read(pending_) && !pending_.empty(),
                  "{}: no frame could be decoded from the video", path);
    pending_t_ns_ = ContainerTime(0);
    has_pending_ = true;
    size_ = pending_.size();
    first_name_ = "frame 0";
  }

  FrameSourceKind kind() const override { return kind_; }
  std::string description() const override {
    return fmt::format("{} {}: {}{}x{}, {} fps",
                       kind_ == FrameSourceKind::kDataset ? "dataset" : "video", path_,
                       count_ > 0 ? fmt::format("{} frames, ", count_) : std::string(), size_.width,
                       size_.height, fps_ > 0 ? fmt::format("{:.3g}", fps_) : "?");
  }
  cv::Size frame_size() const override { return size_; }
  int64_t num_frames() const override {
    return timestamps_.empty() ? count_ : static_cast<int64_t>(timestamps_.size());
  }
  double fps() const override { return fps_; }

 protected:
  bool ReadRaw(int64_t index, bool decode, Frame* f) override {
    f->name = fmt::format("frame {}", index);
    if (has_pending_) {
      has_pending_ = false;
      f->image = pending_;
      pending_.release();
      f->t_ns = Time(index, pending_t_ns_);
      return true;
    }
    if (decode) {
      if (!cap_.read(f->image) || f->image.empty()) return false;
    } else if (!cap_.grab()) {
      return false;
    }
    f->t_ns = Time(index, ContainerTime(index));
    return true;
  }

 private:
  // The container's time of the frame just read (ms → ns), -1 if it gives none.
  int64_t ContainerTime(int64_t index) {
    const double ms = cap_.get(cv::CAP_PROP_POS_MSEC);
    if (!std::isfinite(ms) || ms < 0) return -1;
    if (index > 0 && ms <= 0) return -1;
    return static_cast<int64_t>(std::llround(ms * 1e6));
  }
  int64_t Time(int64_t index, int64_t container_t) {
    int64_t t;
    if (index < static_cast<int64_t>(timestamps_.size())) {
      t = timestamps_[index];
    } else if (container_t >= 0 && container_t > last_t_ns_) {
      t = container_t;
    } else {
      t = TimeFromIndex(index, fps_ > 0 ? fps_ : FallbackFps());
      if (t <= last_t_ns_) t = last_t_ns_ + 1;
    }
    last_t_ns_ = t;
    return t;
  }

  std::string path_;
  std::vector<int64_t> timestamps_;
  FrameSourceKind kind_;
  cv::VideoCapture cap_;
  double fps_ = 0;
  int64_t count_ = -1;
  cv::Size size_;
  cv::Mat pending_;
  int64_t pending_t_ns_ = -1;
  bool has_pending_ = false;
  int64_t last_t_ns_ = -1;
};

class CameraSource : public SourceBase {
 public:
  CameraSource(const std::string& spec, const FrameSourceOptions& o) : SourceBase(o), spec_(spec) {
    bool ok;
    if (std::regex_match(spec, std::regex("\\d+"))) {
      ok = cap_.open(std::stoi(spec), cv::CAP_ANY);
    } else {
      ok = cap_.open(spec, cv::CAP_V4L2);
    }
    PERSEUS_CHECK(ok && cap_.isOpened(), "camera {}: cannot be opened", spec);
    PERSEUS_CHECK(cap_.read(pending_) && !pending_.empty(), "camera {}: delivers no frames", spec);
    pending_t_ns_ = Now();
    size_ = pending_.size();
    first_name_ = "frame 0";
    fps_ = cap_.get(cv::CAP_PROP_FPS);
    if (!(fps_ > 0 && fps_ < 10000)) fps_ = 0;
  }
  FrameSourceKind kind() const override { return FrameSourceKind::kCamera; }
  std::string description() const override {
    return fmt::format("camera {}: {}x{}", spec_, size_.width, size_.height);
  }
  cv::Size frame_size() const override { return size_; }
  int64_t num_frames() const override { return -1; }
  double fps() const override { return fps_; }

 protected:
  bool ReadRaw(int64_t index, bool decode, Frame* f) override {
    f->name = fmt::format("frame {}", index);
    if (!pending_.empty()) {
      f->image = pending_;
      pending_.release();
      f->t_ns = pending_t_ns_;
      return true;
    }
    const bool ok = decode ? cap_.read(f->image) && !f->image.empty() : cap_.grab();
    f->t_ns = Now();  // steady clock: monotonic, shared with the rest of the process
    return ok;
  }

 private:
  static int64_t Now() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
  std::string spec_;
  cv::VideoCapture cap_;
  cv::Size size_;
  cv::Mat pending_;
  int64_t pending_t_ns_ = 0;
  double fps_ = 0;
};

}  // namespace

bool FrameSourceOptions::Check() const {
  PERSEUS_CHECK_GE(every, 1, "frame source: every");
  PERSEUS_CHECK_GE(start, 0, "frame source: start");
  PERSEUS_CHECK(max_frames == -1 || max_frames >= 0,
                "frame source: max_frames must be -1 (all) or >= 0, found {}", max_frames);
  PERSEUS_CHECK(fps >= 0 && std::isfinite(fps), "frame source: fps must be >= 0, found {}", fps);
  return true;
}

std::unique_ptr<FrameSource> CreateFrameSource(const std::string& spec,
                                               const FrameSourceOptions& options) {
  options.Check();
  PERSEUS_CHECK(!spec.empty(), "frame source: no input given");
  if (std::regex_match(spec, std::regex("\\d+")) ||
      std::regex_match(spec, std::regex("/dev/video\\d+"))) {
    return std::make_unique<CameraSource>(spec, options);
  }
  std::error_code ec;
  if (!fs::exists(spec, ec)) {
    PERSEUS_THROW_INPUT(
        "{}: does not exist (expected a video file, an image folder, a dataset folder, or a "
        "camera: /dev/videoN or an integer)",
        spec);
  }
  if (fs::is_directory(spec, ec)) {
    if (Dataset::IsDataset(spec)) {
      const Dataset ds = Dataset::Open(spec);
      const double fps = options.fps > 0 ? options.fps : ds.meta().fps;
      if (!ds.rgb_files().empty()) {
        return std::make_unique<ImageFolderSource>(spec, ds.rgb_files(), ds.timestamps(), fps,
                                                   FrameSourceKind::kDataset, options);
      }
      return std::make_unique<VideoSource>(ds.video_path(), ds.timestamps(),
                                           FrameSourceKind::kDataset, options);
    }
    return std::make_unique<ImageFolderSource>(spec, ListImages(spec), std::vector<int64_t>{},
                                               options.fps, FrameSourceKind::kImageFolder, options);
  }
  return std::make_unique<VideoSource>(spec, std::vector<int64_t>{}, FrameSourceKind::kVideo,
                                       options);
}

void CheckCameraMatchesFrames(const CameraModel& camera, const std::string& camera_path,
                              const FrameSource& source) {
  const cv::Size s = source.frame_size();
  if (s.width != camera.width() || s.height != camera.height()) {
    PERSEUS_THROW_INPUT("{}: the calibration is {}x{} but the frames are {}x{} ({})", camera_path,
                        camera.width(), camera.height(), s.width, s.height, source.description());
  }
}

}  // namespace perseus

// perseus infer --model CARD --input SRC [--camera camera.yaml] [--rectified] --out DIR
//
// Runs one model (segmentation or depth, any runtime its card names) over a video, an image
// folder, a dataset folder (DESIGN §4: rgb/ and timestamps.txt) or one image, and writes for each
// frame, named like the frame:
//   segmentation: labels/<name>.png (8-bit label map), overlay/<name>.png (classes on the frame)
//   depth:        depth/<name>.tiff (CV_32F mm, 0 = invalid), depth_color/<name>.png
// With --camera the frames are preprocessed exactly as for SLAM (fisheye undistortion, aperture
// crop, resize) before the model sees them, and the maps are mapped back into the geometry of the
// input frames so that they overlay the video and line up with its ground truth; --rectified
// keeps the preprocessed geometry instead (and writes the rectified camera beside the maps).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "commands.h"
#include "perseus/camera/calibration_io.h"
#include "perseus/camera/preprocessor.h"
#include "perseus/models/depth_estimator.h"
#include "perseus/models/frame_list.h"
#include "perseus/models/overlay.h"
#include "perseus/models/segmenter.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/logging.h"
#include "perseus/util/progress.h"
#include "perseus/util/timer.h"

namespace perseus::cli {
namespace {

namespace fs = std::filesystem;

struct InferOptions {
  std::string model;
  std::string input;
  std::string camera;
  std::string out;
  bool rectified = false;
  int threads = 2;
  int every = 1;        // process every n-th frame
  int max_frames = -1;  // -1: all
};

// The frames of any supported input, read one at a time.
class FrameReader {
 public:
  explicit FrameReader(const std::string& input) {
    if (fs::is_directory(input)) {
      const bool dataset = fs::is_directory(input + "/rgb");
      files_ = models::ListImages(dataset ? input + "/rgb" : input);
      if (dataset && fs::exists(input + "/timestamps.txt")) {
        std::ifstream ts(input + "/timestamps.txt");
        int64_t t;
        while (ts >> t) t_ns_.push_back(t);
        PERSEUS_CHECK(t_ns_.size() == files_.size(),
                      "{}/timestamps.txt: expected one t_ns per frame ({}), found {}", input,
                      files_.size(), t_ns_.size());
      }
    } else {
      CheckFileExists(input, "input");
      const cv::Mat single = cv::imread(input, cv::IMREAD_COLOR);
      if (!single.empty()) {
        files_ = {input};
      } else {
        video_ = std::make_unique<cv::VideoCapture>(input);
        PERSEUS_CHECK(video_->isOpened(), "input: {} is neither an image nor a readable video",
                      input);
        fps_ = video_->get(cv::CAP_PROP_FPS);
      }
    }
  }

  // Returns false at the end.
  bool Next(cv::Mat* image, std::string* name, models::FrameRef* ref) {
    if (video_) {
      if (!video_->read(*image) || image->empty()) return false;
      *name = fmt::format("{:06d}", index_);
      const double ms = video_->get(cv::CAP_PROP_POS_MSEC);
      ref->t_ns = ms > 0 || index_ == 0 ? static_cast<int64_t>(ms * 1e6)
                                        : static_cast<int64_t>(index_ * 1e9 / std::max(fps_, 1.0));
    } else {
      if (index_ >= static_cast<int64_t>(files_.size())) return false;
      const std::string& path = files_[index_];
      *image = cv::imread(path, cv::IMREAD_COLOR);
      PERSEUS_CHECK(!image->empty(), "input: cannot read image {}", path);
      *name = fs::path(path).stem().string();
      ref->t_ns = t_ns_.empty() ? -1 : t_ns_[index_];
    }
    ref->index = index_++;
    return true;
  }
  // Number of frames if known (-1 for a video whose length the container does not say).
  int64_t size() const {
    if (video_) {
      const double n = video_->get(cv::CAP_PROP_FRAME_COUNT);
      return n > 0 ? static_cast<int64_t>(n) : -1;
    }
    return static_cast<int64_t>(files_.size());
  }
  // A few frames spread over the input, for finding the endoscope circle.
  std::vector<cv::Mat> Sample(int n) const {
    std::vector<cv::Mat> images;
    if (!files_.empty()) {
      for (int k = 0; k < n && k < static_cast<int>(files_.size()); ++k) {
        images.push_back(cv::imread(files_[k * files_.size() / std::min<size_t>(n, files_.size())],
                                    cv::IMREAD_COLOR));
      }
    }
    return images;
  }

 private:
  std::vector<std::string> files_;
  std::vector<int64_t> t_ns_;
  std::unique_ptr<cv::VideoCapture> video_;
  double fps_ = 30.0;
  int64_t index_ = 0;
};

void WriteImage(const std::string& path, const cv::Mat& image) {
  WriteFileAtomically(path, [&](const std::string& tmp) {
    PERSEUS_CHECK(cv::imwrite(tmp, image), "{}: cannot write the image", path);
  });
}

void RunInfer(const InferOptions& o) {
  PERSEUS_CHECK(o.threads >= 1, "--threads: expected >= 1, found {}", o.threads);
  PERSEUS_CHECK(!o.rectified || !o.camera.empty(), "--rectified needs --camera");
  const models::ModelCard card = models::ReadModelCard(o.model);
  models::ModelOptions model_options;
  model_options.num_threads = o.threads;
  std::unique_ptr<models::Segmenter> segmenter;
  std::unique_ptr<models::DepthEstimator> depth;
  if (card.task == models::Task::kSegmentation) {
    segmenter = models::CreateSegmenter(card, model_options);
  } else {
    depth = models::CreateDepthEstimator(card, model_options);
  }
  FrameReader reader(o.input);

  std::unique_ptr<Preprocessor> pre;
  if (!o.camera.empty()) {
    const CameraCalibration calib = ReadCameraCalibration(o.camera);
    PreprocessorOptions pre_options;  // the defaults SLAM uses
    std::vector<cv::Mat> sample = reader.Sample(8);
    if (sample.empty()) {
      // A video: look at its first frame only (reopened below by a fresh reader).
      FrameReader first(o.input);
      cv::Mat image;
      std::string name;
      models::FrameRef ref;
      if (first.Next(&image, &name, &ref)) sample.push_back(image);
    }
    pre_options.circle = models::DetectCircleFromImages(sample);
    pre = std::make_unique<Preprocessor>(*calib.camera, pre_options);
    PERSEUS_LOG_INFO("preprocessing {}x{} -> {}x{} (endoscope circle r = {:.1f} px)",
                     calib.camera->width(), calib.camera->height(), pre_options.output_width,
                     pre_options.output_height, pre_options.circle.radius);
  }

  const char* subdirs_seg[] = {"labels", "overlay"};
  const char* subdirs_depth[] = {"depth", "depth_color"};
  for (const char* sub : segmenter ? subdirs_seg : subdirs_depth) {
    EnsureWritableDirectory(o.out + "/" + sub);
  }
  if (o.rectified) {
    WriteCameraCalibration(o.out + "/camera_rectified.yaml", pre->output_camera());
  }

  int64_t total = reader.size();
  if (total > 0) total = (total + o.every - 1) / o.every;
  if (o.max_frames > 0 && (total < 0 || total > o.max_frames)) total = o.max_frames;
  ProgressReporter progress("infer", std::max<int64_t>(total, 1));
  cv::Mat raw;
  std::string name;
  models::FrameRef ref;
  int frames = 0;
  int64_t nonfinite = 0, out_of_range = 0;
  double model_s = 0.0;
  while (reader.Next(&raw, &name, &ref)) {
    if (ref.index % o.every != 0) continue;
    if (o.max_frames > 0 && frames >= o.max_frames) break;
    cv::Mat image = raw;
    cv::Mat valid;
    if (pre) {
      Preprocessor::Frame f = pre->Process(raw);
      image = f.image;
      valid = f.valid_mask;
    }
    const cv::Mat& shown = o.rectified || !pre ? image : raw;
    if (segmenter) {
      Stopwatch watch;
      models::Segmentation s = segmenter->Segment(image, ref);
      model_s += watch.ElapsedSeconds();
      cv::Mat labels = s.labels;
      if (pre) {
        labels.setTo(0, valid == 0);
        if (!o.rectified) labels = pre->UnprocessLabels(labels);
      }
      WriteImage(o.out + "/labels/" + name + ".png", labels);
      WriteImage(o.out + "/overlay/" + name + ".png",
                 models::OverlayLabels(shown, labels, card.classes));
    } else {
      Stopwatch watch;
      models::DepthPrediction d = depth->Estimate(image, ref);
      model_s += watch.ElapsedSeconds();
      nonfinite += d.num_nonfinite;
      out_of_range += d.num_out_of_range;
      cv::Mat mm = d.depth_mm;
      if (pre) {
        mm.setTo(0.0f, valid == 0);
        if (!o.rectified) mm = pre->UnprocessDepth(mm);
      }
      WriteImage(o.out + "/depth/" + name + ".tiff", mm);
      WriteImage(o.out + "/depth_color/" + name + ".png", models::ColorizeDepth(mm, mm > 0.0f));
    }
    ++frames;
    progress.Increment(name);
  }
  progress.Finish();
  PERSEUS_CHECK(frames > 0, "input: {} has no frames", o.input);
  const double ms = 1e3 * model_s / frames;
  std::string summary = fmt::format(
      "model: {}\ncard: {}\ntask: {}\nruntime: {}\ninput: {}\nframes: {}\n"
      "geometry: {}\nmodel_ms_per_frame: {:.3f}\n",
      card.name, o.model, models::ToString(card.task), models::ToString(card.runtime), o.input,
      frames, !pre ? "input" : (o.rectified ? "rectified" : "input (raw)"), ms);
  if (depth) {
    summary +=
        fmt::format("nonfinite_values: {}\nout_of_range_values: {}\n", nonfinite, out_of_range);
  }
  WriteTextFileAtomically(o.out + "/infer.yaml", summary);
  std::printf("%s: %d frames -> %s (%.2f ms per frame in the model)\n", card.name.c_str(), frames,
              o.out.c_str(), ms);
  if (nonfinite > 0) {
    PERSEUS_LOG_WARN("the model produced {} NaN/inf depth values; they were masked out", nonfinite);
  }
}

}  // namespace

void AddInferCommand(CLI::App& app) {
  auto o = std::make_shared<InferOptions>();
  CLI::App* cmd = app.add_subcommand(
      "infer", "Run a segmentation or depth model over frames; write maps and colour overlays");
  cmd->add_option("--model", o->model, "Model card (YAML)")->required();
  cmd->add_option("--input", o->input, "Video, image folder, dataset folder or image")->required();
  cmd->add_option("--camera", o->camera,
                  "Calibration of the input frames: preprocess them as for SLAM first");
  cmd->add_flag("--rectified", o->rectified,
                "With --camera: keep the preprocessed geometry instead of mapping back");
  cmd->add_option("--out", o->out, "Output folder")->required();
  cmd->add_option("--threads", o->threads, "Inference threads (default 2)");
  cmd->add_option("--every", o->every, "Process every n-th frame (default 1)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-frames", o->max_frames, "Stop after this many frames");
  cmd->callback([o] { RunInfer(*o); });
}

}  // namespace perseus::cli

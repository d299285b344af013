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
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "commands.h"
#include "perseus/camera/calibration_io.h"
#include "perseus/camera/preprocessor.h"
#include "perseus/io/frame_source.h"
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

// The frames of any supported input: a single image, or any frame source `run` reads (video,
// image folder, dataset folder, live camera), named like the input's files.
class FrameReader {
 public:
  FrameReader(const std::string& input, const FrameSourceOptions& options) {
    std::error_code ec;
    if (fs::is_regular_file(input, ec)) {
      const cv::Mat single = cv::imread(input, cv::IMREAD_COLOR);
      if (!single.empty()) {
        single_ = single;
        single_name_ = fs::path(input).stem().string();
        return;
      }
    }
    source_ = CreateFrameSource(input, options);
  }

  // Returns false at the end.
  bool Next(cv::Mat* image, std::string* name, models::FrameRef* ref) {
    if (!source_) {
      if (single_.empty()) return false;
      *image = single_;
      single_.release();
      *name = single_name_;
      ref->index = 0;
      ref->t_ns = -1;
      return true;
    }
    Frame f;
    if (!source_->Next(&f)) return false;
    *image = f.image;
    // Files keep their names; video and camera frames are numbered.
    const bool from_file = fs::path(f.name).has_extension();
    *name = from_file ? fs::path(f.name).stem().string() : fmt::format("{:06d}", f.index);
    ref->index = f.index;
    ref->t_ns = f.t_ns;
    return true;
  }
  // Number of frames before sampling if known (-1 otherwise).
  int64_t size() const { return source_ ? source_->num_frames() : 1; }

 private:
  cv::Mat single_;
  std::string single_name_;
  std::unique_ptr<FrameSource> source_;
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
  FrameSourceOptions source_options;
  source_options.every = o.every;
  source_options.max_frames = o.max_frames;
  FrameReader reader(o.input, source_options);

  std::unique_ptr<Preprocessor> pre;
  if (!o.camera.empty()) {
    const CameraCalibration calib = ReadCameraCalibration(o.camera);
    PreprocessorOptions pre_options;  // the defaults SLAM uses
    // The endoscope circle from the first frames (a fresh reader; the input is read again).
    std::vector<cv::Mat> sample;
    {
      FrameSourceOptions first_options;
      first_options.max_frames = 8;
      FrameReader first(o.input, first_options);
      cv::Mat image;
      std::string name;
      models::FrameRef ref;
      while (first.Next(&image, &name, &ref)) sample.push_back(image);
    }
    pre_options.circle = models::DetectCircleFromImages(sample);
    pre = std::make_unique<Preprocessor>(*calib.camera, pre_options);
    PERSEUS_LOG_INFO("preprocessing {}x{} -> {}x{} (endoscope circle r = {:.1f} px)",
                     calib.camera->width(), calib.camera->height(), pre_options.output_width,
                     pre_options.output_height, pre_options.circle.radius);
    // A depth model sees the rectified frames: their focal length, for a model trained with
    // another one (card input.focal_px; as in perseus run).
    if (depth) models::SetRectifiedCamera(pre->output_camera(), depth.get());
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
  cmd->add_option("--threads", o->threads, "Inference threads (default 2)")->check(GreaterThan(0));
  cmd->add_option("--every", o->every, "Process every n-th frame (default 1)")
      ->check(GreaterThan(0));
  cmd->add_option("--max-frames", o->max_frames, "Stop after this many frames (-1: all)")
      ->check(AtLeast(-1));
  cmd->callback([o] { RunInfer(*o); });
}

}  // namespace perseus::cli

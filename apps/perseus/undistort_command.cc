// perseus undistort — writes the preprocessed frames (what the SLAM sees) and their camera.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <regex>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "commands.h"
#include "perseus/camera/calibration_io.h"
#include "perseus/camera/preprocessor.h"
#include "perseus/io/dataset.h"
#include "perseus/io/frame_source.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/logging.h"
#include "perseus/util/progress.h"
#include "perseus/util/timer.h"

namespace perseus::cli {
namespace {
namespace fs = std::filesystem;

struct UndistortArgs {
  std::string input;
  std::string camera;
  std::string out;
  std::string size = "384x384";
  double balance = 0.0;
  double crop_margin = PreprocessorOptions{}.crop_margin;
  std::string circle = "auto";
  int every = 1;
  int64_t max_frames = -1;
};

// The aperture from the per-pixel maximum of up to 30 frames spread over the source.
EndoscopeCircle DetectCircleInSource(const std::string& input) {
  std::unique_ptr<FrameSource> probe = CreateFrameSource(input);
  FrameSourceOptions so;
  if (probe->num_frames() > 30) so.every = static_cast<int>(probe->num_frames() / 30);
  so.max_frames = 30;
  probe = CreateFrameSource(input, so);
  cv::Mat max_image;
  Frame f;
  while (probe->Next(&f)) {
    if (max_image.empty()) {
      max_image = f.image.clone();
    } else {
      cv::max(max_image, f.image, max_image);
    }
  }
  return max_image.empty() ? EndoscopeCircle{} : DetectEndoscopeCircle(max_image);
}

void RunUndistort(const UndistortArgs& args) {
  PreprocessorOptions opt;
  {
    static const std::regex re("^(\\d+)x(\\d+)$");
    std::smatch m;
    PERSEUS_CHECK(std::regex_match(args.size, m, re),
                  "--size: expected WIDTHxHEIGHT (multiples of 8), found '{}'", args.size);
    opt.output_width = std::stoi(m[1]);
    opt.output_height = std::stoi(m[2]);
  }
  opt.balance = args.balance;
  opt.crop_margin = args.crop_margin;
  const CameraCalibration calib = ReadCameraCalibration(args.camera);
  FrameSourceOptions so;
  so.every = args.every;
  so.max_frames = args.max_frames;
  std::unique_ptr<FrameSource> frames = CreateFrameSource(args.input, so);
  CheckCameraMatchesFrames(*calib.camera, args.camera, *frames);
  if (args.circle == "auto") {
    opt.circle = DetectCircleInSource(args.input);
    if (opt.circle.valid()) {
      PERSEUS_LOG_INFO("undistort: aperture circle at ({:.1f}, {:.1f}), radius {:.1f} px",
                       opt.circle.cx, opt.circle.cy, opt.circle.radius);
    } else {
      PERSEUS_LOG_INFO("undistort: no black border found; the whole image is used");
    }
  } else {
    opt.circle = ParseEndoscopeCircle(args.circle, "--circle");
  }
  opt.Check();
  const Preprocessor pre(*calib.camera, opt);

  // Depth and masks travel with the frames when the input is a dataset folder.
  std::unique_ptr<Dataset> ds;
  if (frames->kind() == FrameSourceKind::kDataset) {
    ds = std::make_unique<Dataset>(Dataset::Open(args.input));
  }
  EnsureWritableDirectory(args.out);
  const fs::path out(args.out);
  EnsureWritableDirectory((out / "rgb").string());
  if (ds && ds->has_depth()) EnsureWritableDirectory((out / "depth").string());
  if (ds && ds->has_masks()) EnsureWritableDirectory((out / "mask").string());

  auto write_image = [](const std::string& path, const cv::Mat& m) {
    WriteFileAtomically(path, [&](const std::string& tmp) {
      PERSEUS_CHECK(cv::imwrite(tmp, m), "{}: cannot write the image", path);
    });
  };
  ProgressReporter progress("undistort", frames->num_frames() > 0
                                             ? (frames->num_frames() + args.every - 1) / args.every
                                             : 0);
  std::vector<int64_t> times;
  double process_s = 0;
  Frame f;
  while (frames->Next(&f)) {
    Preprocessor::Frame p;
    {
      ScopedTimer timer(&process_s);
      p = pre.Process(f.image);
    }
    const std::string stem = fmt::format("{:06d}", times.size());
    write_image((out / "rgb" / (stem + ".png")).string(), p.image);
    if (ds) {
      const cv::Mat depth = ds->ReadDepth(f.index);
      if (!depth.empty()) {
        write_image((out / "depth" / (stem + ".tiff")).string(), pre.ProcessDepth(depth));
      }
      const cv::Mat mask = ds->ReadMask(f.index);
      if (!mask.empty()) {
        write_image((out / "mask" / (stem + ".png")).string(), pre.ProcessLabels(mask));
      }
    }
    times.push_back(f.t_ns);
    progress.Increment();
  }
  progress.Finish();
  PERSEUS_CHECK(!times.empty(), "undistort: {} gave no frames", args.input);
  write_image((out / "valid_mask.png").string(), pre.valid_mask());
  WriteCameraCalibration((out / "camera.yaml").string(), pre.output_camera(), calib.rms_px);
  WriteTimestamps((out / "timestamps.txt").string(), times);
  WriteTextFileAtomically(
      (out / "meta.yaml").string(),
      fmt::format("generator: perseus undistort\nsource: \"{}\"\nsource_camera: \"{}\"\n"
                  "fps: {}\nimage_width: {}\nimage_height: {}\nframes: {}\n"
                  "depth_format: depth/NNNNNN.tiff float32 mm (z, unchanged by the "
                  "preprocessing)\ndepth_scale_mm: 1.0\n"
                  "preprocessing:\n  balance: {}\n  crop_margin: {}\n"
                  "  circle: [{}, {}, {}]\n",
                  args.input, args.camera, frames->fps(), opt.output_width, opt.output_height,
                  times.size(), opt.balance, opt.crop_margin, opt.circle.cx, opt.circle.cy,
                  opt.circle.radius));

  const PinholeCamera& cam = pre.output_camera();
  std::printf("%zu frames of %s -> %s (%dx%d)\n", times.size(), frames->description().c_str(),
              args.out.c_str(), cam.width(), cam.height());
  std::printf("  rectified camera  fx %.4f  fy %.4f  cx %.4f  cy %.4f px (pinhole)\n", cam.fx(),
              cam.fy(), cam.cx(), cam.cy());
  std::printf("  field of view     %.1f deg horizontal, valid pixels %.1f%%\n",
              2 * std::atan(cam.width() / (2 * cam.fx())) * 180 / M_PI,
              100.0 * cv::countNonZero(pre.valid_mask()) / pre.valid_mask().total());
  std::printf("  preprocessing     %.3f ms per frame\n", 1e3 * process_s / times.size());
}

}  // namespace

void AddUndistortCommand(CLI::App& app) {
  auto args = std::make_shared<UndistortArgs>();
  CLI::App* cmd = app.add_subcommand(
      "undistort", "Write the preprocessed frames (rectified, cropped, resized) and their camera");
  cmd->add_option("--input", args->input,
                  "Video, image folder, dataset folder, or camera (/dev/videoN or an integer)")
      ->required();
  cmd->add_option("--camera", args->camera, "Calibration of the raw frames (camera.yaml)")
      ->required();
  cmd->add_option("--out", args->out,
                  "Output folder: rgb/, valid_mask.png, camera.yaml (rectified pinhole), "
                  "timestamps.txt, and depth/ and mask/ for a dataset")
      ->required();
  cmd->add_option("--size", args->size, "Output size WIDTHxHEIGHT (multiples of 8)")
      ->capture_default_str();
  cmd->add_option("--balance", args->balance,
                  "0: only valid pixels (no black corners) ... 1: every valid raw pixel")
      ->capture_default_str()
      ->check(AtLeast(0) & AtMost(1));
  cmd->add_option("--crop-margin", args->crop_margin,
                  "Share of the aperture radius excluded at its rim")
      ->capture_default_str()
      ->check(AtLeast(0) & LessThan(0.5));
  cmd->add_option("--circle", args->circle, "Endoscope aperture: auto, none, or CX,CY,R (px)")
      ->capture_default_str();
  cmd->add_option("--every", args->every, "Use every N-th frame")
      ->capture_default_str()
      ->check(GreaterThan(0));
  cmd->add_option("--max-frames", args->max_frames, "Stop after N frames (-1: all)")
      ->capture_default_str()
      ->check(AtLeast(-1));
  cmd->callback([args] { RunUndistort(*args); });
}

}  // namespace perseus::cli

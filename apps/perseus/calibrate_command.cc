// perseus calibrate — fisheye (or pinhole) camera calibration from checkerboard images or a video.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "commands.h"
#include "perseus/camera/calibration.h"
#include "perseus/camera/calibration_io.h"
#include "perseus/io/dataset.h"
#include "perseus/io/frame_source.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/logging.h"
#include "perseus/util/progress.h"

namespace perseus::cli {
namespace {
namespace fs = std::filesystem;

struct CalibrateArgs {
  std::string images;
  std::string board;
  double square = 0.0;
  std::string model = "fisheye";
  int every = 1;
  std::string output;
  std::string report;
  std::string circle = "auto";
};

void RunCalibrate(CalibrateArgs args) {
  CalibrationOptions opt;
  PERSEUS_CHECK(args.model == "fisheye" || args.model == "pinhole",
                "--model: expected fisheye or pinhole, found '{}'", args.model);
  opt.model = args.model == "fisheye" ? CameraModelType::kFisheye : CameraModelType::kPinhole;

  // A dataset folder means its calib/ images; the board may come from its meta.yaml.
  std::string source = args.images;
  DatasetMeta meta;
  std::error_code ec;
  if (fs::is_directory(source, ec)) {
    fs::path dir(source);
    if (Dataset::IsDataset(source) && fs::is_directory(dir / "calib", ec)) {
      meta = Dataset::Open(source).meta();
      source = (dir / "calib").string();
    } else if (fs::exists(dir.parent_path() / "meta.yaml", ec) &&
               Dataset::IsDataset(dir.parent_path().string())) {
      meta = Dataset::Open(dir.parent_path().string()).meta();
    }
  }
  if (!args.board.empty()) {
    ParseBoardSize(args.board, &opt.board, "--board");
  } else {
    PERSEUS_CHECK(meta.board_cols > 0 && meta.board_rows > 0,
                  "--board: required (COLSxROWS inner corners, e.g. 9x6); no meta.yaml with "
                  "calibration_board found next to {}",
                  args.images);
    opt.board.cols = meta.board_cols;
    opt.board.rows = meta.board_rows;
  }
  if (args.square > 0) {
    opt.board.square_size = args.square;
  } else {
    PERSEUS_CHECK(meta.board_square_mm > 0,
                  "--square: required (square size in mm); no meta.yaml with "
                  "calibration_board.square_mm found next to {}",
                  args.images);
    opt.board.square_size = meta.board_square_mm;
  }
  if (args.circle != "auto") opt.circle = ParseEndoscopeCircle(args.circle, "--circle");
  if (args.circle == "none") opt.min_edge_coverage = 0.0;  // no aperture: edges are corners
  opt.Check();

  FrameSourceOptions so;
  so.every = args.every;
  std::unique_ptr<FrameSource> frames = CreateFrameSource(source, so);
  PERSEUS_LOG_INFO("calibrate: {} ({}x{} board, {:.3g} mm squares, {} model)",
                   frames->description(), opt.board.cols, opt.board.rows, opt.board.square_size,
                   args.model);
  CheckerboardCalibrator calib(opt);
  const int64_t total =
      frames->num_frames() > 0 ? (frames->num_frames() + args.every - 1) / args.every : 0;
  ProgressReporter progress("detect", total);
  Frame f;
  int found = 0;
  while (frames->Next(&f)) {
    const CalibrationView& v = calib.AddImage(f.name, f.image);
    found += v.status == "used";
    progress.Increment(fmt::format("{} boards", found));
  }
  progress.Finish(fmt::format("{} boards", found));

  const CalibrationResult r = calib.Calibrate();
  std::printf("%-24s %-11s %8s  %s\n", "view", "detector", "RMS px", "status");
  for (const CalibrationView& v : r.views) {
    std::printf("%-24s %-11s %8s  %s\n", v.name.c_str(), v.method.c_str(),
                v.rms_px >= 0 ? fmt::format("{:.3f}", v.rms_px).c_str() : "-", v.status.c_str());
  }
  const CameraModel& cam = *r.camera;
  std::printf("\n%s model from %d of %zu views, RMS reprojection error %.4f px\n",
              cam.name().c_str(), r.num_used, r.views.size(), r.rms_px);
  std::printf("  image size       %d x %d px\n", cam.width(), cam.height());
  std::printf("  focal length     fx %.4f  fy %.4f px\n", cam.fx(), cam.fy());
  std::printf("  principal point  cx %.4f  cy %.4f px\n", cam.cx(), cam.cy());
  const Eigen::VectorXd d = cam.distortion();
  std::printf("  distortion      ");
  for (int i = 0; i < d.size(); ++i) std::printf(" %.6g", d[i]);
  std::printf("\n  coverage         %.0f%% of the field of view, outer ring %.0f%%",
              100 * r.coverage, 100 * r.edge_coverage);
  if (r.circle.valid()) {
    std::printf(" (aperture circle %.1f, %.1f r %.1f px)", r.circle.cx, r.circle.cy,
                r.circle.radius);
  }
  std::printf("\n");
  for (const std::string& w : r.warnings) PERSEUS_LOG_WARN("calibrate: {}", w);

  WriteCameraCalibration(args.output, cam, r.rms_px);
  std::string report = args.report;
  if (report.empty()) {
    fs::path p(args.output);
    report = (p.parent_path() / (p.stem().string() + "_coverage.png")).string();
  }
  const cv::Mat picture = calib.DrawReport(r);
  WriteFileAtomically(report, [&](const std::string& tmp) {
    PERSEUS_CHECK(cv::imwrite(tmp, picture), "{}: cannot write the picture", report);
  });
  std::printf("written %s and %s\n", args.output.c_str(), report.c_str());
}

}  // namespace

void AddCalibrateCommand(CLI::App& app) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate", "Camera calibration (fisheye by default) from checkerboard images or a video");
  cmd->add_option("--images", args->images,
                  "Folder of board images, a video, or a dataset folder (uses its calib/)")
      ->required();
  cmd->add_option("--board", args->board,
                  "Inner corners COLSxROWS, e.g. 9x6 (default: the dataset's meta.yaml)");
  cmd->add_option("--square", args->square, "Square size in mm (default: the dataset's meta.yaml)")
      ->check(GreaterThan(0));
  cmd->add_option("--model", args->model, "Lens model: fisheye or pinhole")->capture_default_str();
  cmd->add_option("--every", args->every, "Use every N-th image or video frame")
      ->capture_default_str()
      ->check(GreaterThan(0));
  cmd->add_option("--circle", args->circle,
                  "Endoscope aperture for the coverage: auto, none, or CX,CY,R (px)")
      ->capture_default_str();
  cmd->add_option("-o,--output", args->output, "Output calibration YAML")->required();
  cmd->add_option("--report", args->report,
                  "Coverage and residual picture (default: <output>_coverage.png)");
  cmd->callback([args] { RunCalibrate(*args); });
}

}  // namespace perseus::cli

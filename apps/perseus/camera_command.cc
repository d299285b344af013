// perseus camera info FILE — prints a calibration file after validating it.
#include <cmath>
#include <cstdio>
#include <string>

#include "commands.h"
#include "perseus/camera/calibration_io.h"

namespace perseus::cli {
namespace {

// Field of view along the image's horizontal and vertical centre lines and its diagonal.
void PrintFieldOfView(const CameraModel& cam) {
  auto angle_between = [&](const Vec2& a, const Vec2& b) {
    Eigen::Vector3d ra, rb;
    if (!cam.Unproject(a, &ra) || !cam.Unproject(b, &rb)) return std::nan("");
    return std::acos(std::clamp(ra.dot(rb), -1.0, 1.0)) * 180.0 / M_PI;
  };
  const double w = cam.width() - 1, h = cam.height() - 1;
  std::printf("  field of view     %.1f° horizontal, %.1f° vertical, %.1f° diagonal\n",
              angle_between({0, cam.cy()}, {w, cam.cy()}),
              angle_between({cam.cx(), 0}, {cam.cx(), h}), angle_between({0, 0}, {w, h}));
}

}  // namespace

void AddCameraCommand(CLI::App& app) {
  CLI::App* camera = app.add_subcommand("camera", "Inspect a camera calibration file");
  camera->require_subcommand(1);
  CLI::App* info = camera->add_subcommand("info", "Validate and print a calibration YAML");
  auto path = std::make_shared<std::string>();
  info->add_option("file", *path, "Calibration file (OpenCV YAML)")->required();
  info->callback([path] {
    const CameraCalibration calib = ReadCameraCalibration(*path);
    const CameraModel& cam = *calib.camera;
    std::printf("%s\n", path->c_str());
    std::printf("  model             %s\n", cam.name().c_str());
    std::printf("  image size        %d x %d px\n", cam.width(), cam.height());
    std::printf("  focal length      fx %.3f  fy %.3f px\n", cam.fx(), cam.fy());
    std::printf("  principal point   cx %.3f  cy %.3f px\n", cam.cx(), cam.cy());
    const Eigen::VectorXd d = cam.distortion();
    std::printf("  distortion       ");
    for (int i = 0; i < d.size(); ++i) std::printf(" %.6g", d[i]);
    std::printf("\n");
    PrintFieldOfView(cam);
    if (calib.rms_px >= 0) std::printf("  calibration RMS   %.3f px\n", calib.rms_px);
  });
}

}  // namespace perseus::cli

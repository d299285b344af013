// perseus_prepare_training_data — turns simulated dataset folders (DESIGN §4: camera.yaml, or
// camera_water.yaml under water; rgb/, depth/, mask/) into the preprocessed frames the learned
// models see at run time: the same camera::Preprocessor as SLAM and `perseus infer --camera`
// (default options, endoscope circle detected from the first frames), applied to the image
// (bilinear), the depth and the labels (nearest). training/train.py reads the result.
//
//   perseus_prepare_training_data --dataset /tmp/sim/cao_1 --out /tmp/prep/cao_1 [--every 2]
//
// Writes out/rgb/NNNNNN.png, out/depth/NNNNNN.tiff (CV_32F mm, 0 = none), out/mask/NNNNNN.png,
// out/valid.png (the aperture's valid mask) and out/camera_rectified.yaml.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include "perseus/camera/calibration_io.h"
#include "perseus/camera/preprocessor.h"
#include "perseus/models/frame_list.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  CLI::App app{"Preprocess simulated datasets for training the PERSEUS demo models"};
  std::string dataset, out;
  int every = 1, size = 384;
  app.add_option("--dataset", dataset, "Simulated dataset folder")->required();
  app.add_option("--out", out, "Output folder")->required();
  app.add_option("--every", every, "Keep every n-th frame")->check(CLI::PositiveNumber);
  app.add_option("--size", size, "Preprocessed size (square, multiple of 8)");
  std::string camera;
  app.add_option("--camera", camera,
                 "Calibration of the raw frames (default: the dataset's camera_water.yaml when it "
                 "has one, i.e. under water, else its camera.yaml)");
  CLI11_PARSE(app, argc, argv);
  try {
    if (camera.empty()) {
      camera = dataset +
               (fs::exists(dataset + "/camera_water.yaml") ? "/camera_water.yaml" : "/camera.yaml");
    }
    const perseus::CameraCalibration calib = perseus::ReadCameraCalibration(camera);
    const std::vector<std::string> frames = perseus::models::ListImages(dataset + "/rgb");
    perseus::PreprocessorOptions options;
    options.output_width = options.output_height = size;
    options.circle = perseus::models::DetectCircleFromFrames(frames);
    const perseus::Preprocessor pre(*calib.camera, options);
    for (const char* sub : {"rgb", "depth", "mask"}) fs::create_directories(out + "/" + sub);
    cv::imwrite(out + "/valid.png", pre.valid_mask());
    perseus::WriteCameraCalibration(out + "/camera_rectified.yaml", pre.output_camera());
    int written = 0;
    for (size_t i = 0; i < frames.size(); i += every) {
      const std::string stem = fs::path(frames[i]).stem().string();
      const cv::Mat image = cv::imread(frames[i], cv::IMREAD_COLOR);
      std::string depth_path = dataset + "/depth/" + stem + ".tiff";
      if (!fs::exists(depth_path)) depth_path = dataset + "/depth/" + stem + ".png";
      cv::Mat depth = cv::imread(depth_path, cv::IMREAD_UNCHANGED);
      const cv::Mat mask = cv::imread(dataset + "/mask/" + stem + ".png", cv::IMREAD_UNCHANGED);
      PERSEUS_CHECK(!image.empty() && !depth.empty() && !mask.empty(),
                    "{}: frame {} lacks rgb, depth or mask", dataset, stem);
      if (depth.type() == CV_16U) {
        // The simulator's 16-bit option: scale in meta.yaml (0.01 mm by default).
        depth.convertTo(depth, CV_32F, 0.01);
      }
      cv::imwrite(out + "/rgb/" + stem + ".png", pre.Process(image).image);
      cv::imwrite(out + "/depth/" + stem + ".tiff", pre.ProcessDepth(depth));
      cv::imwrite(out + "/mask/" + stem + ".png", pre.ProcessLabels(mask));
      ++written;
    }
    std::printf("%s: %d frames -> %s (%dx%d, circle r=%.1f px, %s)\n", dataset.c_str(), written,
                out.c_str(), size, size, options.circle.radius,
                fs::path(camera).filename().c_str());
  } catch (const perseus::Error& e) {
    std::fprintf(stderr, "perseus_prepare_training_data: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

#include "perseus/pipeline/benchmark.h"

#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "perseus/camera/calibration_io.h"
#include "perseus/camera/preprocessor.h"
#include "perseus/models/depth_estimator.h"
#include "perseus/models/frame_list.h"
#include "perseus/sim/dataset.h"
#include "perseus/util/file_util.h"
#include "perseus/util/testing.h"

namespace perseus::pipeline {
namespace {

using ::testing::HasSubstr;

TEST(BenchSfmOptions, AreValidOnceTheFoldersAreGiven) {
  sfm::SfmOptions o = BenchSfmOptions();
  o.input = "in";
  o.camera_path = "camera.yaml";
  o.out_dir = "out";
  EXPECT_NO_THROW(o.Validate());
  EXPECT_GT(o.source.every, 1) << "SfM on every frame takes far too long for the bench";
}

TEST(BenchSequences, TheSubmergedOneRunsWithItsInWaterCalibration) {
  BenchOptions options;
  options.models_dir = "models";
  BenchOptions water = options;
  water.depth_under_water = "elsewhere/perseus_depth_water.yaml";
  int submerged = 0;
  for (const BenchSequence& seq : DefaultBenchSequences()) {
    EXPECT_EQ(BenchCameraPath("/data/" + seq.name, seq),
              "/data/" + seq.name + (seq.submerged ? "/camera_water.yaml" : "/camera.yaml"));
    EXPECT_EQ(BenchDepthCardPath(options, seq), "models/perseus_depth.yaml");
    EXPECT_EQ(BenchDepthCardPath(water, seq),
              seq.submerged ? water.depth_under_water : "models/perseus_depth.yaml");
    submerged += seq.submerged;
  }
  EXPECT_EQ(submerged, 1);
}

// With true_depth_prior every sequence's RGB-D runs take its rendered depth folder (a measured
// prior) instead of a card, and their columns say so.
TEST(BenchSequences, TheTrueDepthPriorIsEachSequencesRenderedDepth) {
  BenchOptions options;
  options.models_dir = "models";
  options.depth_under_water = "models/perseus_depth_water.yaml";
  for (const BenchSequence& seq : DefaultBenchSequences()) {
    EXPECT_EQ(BenchDepthPrior(options, seq, "/data/" + seq.name), BenchDepthCardPath(options, seq));
  }
  options.true_depth_prior = true;
  for (const BenchSequence& seq : DefaultBenchSequences()) {
    EXPECT_EQ(BenchDepthPrior(options, seq, "/data/" + seq.name), "/data/" + seq.name + "/depth");
  }
  BenchRun rgbd, rgb;
  rgbd.sequence = rgb.sequence = DefaultBenchSequences()[0];
  rgbd.mode = SlamMode::kRgbd;
  rgbd.true_depth_prior = true;
  rgb.mode = SlamMode::kRgb;
  const std::string table = FormatBenchTables({rgb, rgbd});
  EXPECT_THAT(table, HasSubstr(rgbd.sequence.name + " RGB-D true depth"));
  EXPECT_THAT(table, HasSubstr(rgb.sequence.name + " RGB "));
}

// Mean relative error of a depth card's prediction on a dataset's frames, preprocessed through
// the calibration `camera` as perseus run does (the rectified camera given to the model), inside
// the aperture and where the true depth is in (0.5, 200) mm.
double DepthAbsRel(const std::string& card, const std::string& data, const std::string& camera) {
  const CameraCalibration calib = ReadCameraCalibration(camera);
  const std::vector<std::string> frames = models::ListImages(data + "/rgb");
  PreprocessorOptions po;
  po.circle = models::DetectCircleFromFrames(frames);
  const Preprocessor pre(*calib.camera, po);
  auto depth = models::LoadDepthEstimator(card);
  models::SetRectifiedCamera(pre.output_camera(), depth.get());
  double sum = 0;
  int64_t count = 0;
  for (const std::string& path : frames) {
    const std::string stem = std::filesystem::path(path).stem().string();
    const cv::Mat image = pre.Process(cv::imread(path, cv::IMREAD_COLOR)).image;
    const cv::Mat truth =
        pre.ProcessDepth(cv::imread(data + "/depth/" + stem + ".tiff", cv::IMREAD_UNCHANGED));
    const models::DepthPrediction d = depth->Estimate(image);
    for (int y = 0; y < truth.rows; ++y) {
      for (int x = 0; x < truth.cols; ++x) {
        const float t = truth.at<float>(y, x);
        if (!pre.valid_mask().at<uint8_t>(y, x) || !d.valid.at<uint8_t>(y, x) || t <= 0.5f ||
            t >= 200.f) {
          continue;
        }
        sum += std::abs(d.depth_mm.at<float>(y, x) - t) / t;
        ++count;
      }
    }
  }
  EXPECT_GT(count, 0) << data;
  return count > 0 ? sum / count : 1e9;
}

// The in-water depth model is the better one under water, frame by frame: a short submerged BPH
// phantom the models were not trained on, through its in-water calibration (the in-air model
// takes its scale from the canonical view there).
TEST(BenchSequences, TheInWaterDepthModelIsTheBetterOneUnderWater) {
  sim::SimulatorOptions o;
  o.phantom = sim::PhantomKind::kBph;
  o.submerged = true;
  o.seed = 9032;
  o.frames = 6;
  o.fps = 0.3;  // six frames spread over the whole exploration (20 s)
  o.calib_images = 0;
  const std::string data = testing::TempDir() + "/bench_submerged";
  sim::WriteDataset(o, data);
  const std::string models = testing::SourceDir() + "/models";
  const double in_water =
      DepthAbsRel(models + "/perseus_depth_water.yaml", data, data + "/camera_water.yaml");
  const double in_air =
      DepthAbsRel(models + "/perseus_depth.yaml", data, data + "/camera_water.yaml");
  EXPECT_LT(in_water, 0.10);
  EXPECT_LT(in_water, 0.5 * in_air) << "in air " << in_air;
  std::filesystem::remove_all(data);
}

TEST(BenchTables, AFailedSfmColumnSaysFailedBesideTheSlamNumbers) {
  BenchRun sfm;
  sfm.sequence.name = "cao-1";
  sfm.sfm = true;
  sfm.error = "sfm: COLMAP is not installed";
  BenchRun slam;
  slam.sequence.name = "cao-1";
  slam.mode = SlamMode::kRgbd;
  slam.ok = true;
  slam.summary.points = 1234;
  slam.summary.frames = 600;
  const std::string t = FormatBenchTables({sfm, slam});
  EXPECT_THAT(t, HasSubstr("| cao-1 SfM | cao-1 RGB-D |"));
  EXPECT_THAT(t, ::testing::ContainsRegex("\\| points +\\| +failed \\| +1234 \\|"));
  EXPECT_THAT(t, HasSubstr("cao-1 SfM failed: sfm: COLMAP is not installed"));
  const auto j = nlohmann::json::parse(FormatBenchJson({sfm}));
  EXPECT_EQ(j[0]["mode"], "SfM");
  EXPECT_EQ(j[0]["ok"], false);
}

// The fiducial scale comes with the standard error over its pairs and the ratio with the true
// depth at the marks, in the table and (with every pair) in the JSON.
TEST(BenchTables, TheFiducialScaleComesWithItsSpreadAndTheTrueDepthsRatio) {
  BenchRun run;
  run.sequence.name = "bph-1";
  run.mode = SlamMode::kRgbd;
  run.ok = true;
  run.run_dir = testing::TempDir() + "/bench_run";
  std::filesystem::create_directories(run.run_dir);
  WriteTextFileAtomically(run.run_dir + "/summary.json", "{}\n");
  FiducialScale f;
  f.pairs = {{1, 10.0, 10.3, 10.01, 4, 5}, {2, 20.0, 19.9, 20.02, 3, 3}};
  f.measured = 2;
  f.mean_ratio = 1.0125;
  f.ratio_sd = 0.0247;  // standard error 0.0247 / √2 = 0.0175
  f.mean_ratio_true_depth = 1.001;
  run.fiducials = f;
  const std::string t = FormatBenchTables({run});
  EXPECT_THAT(t, ::testing::ContainsRegex("\\| scale vs fiducials \\(%\\) +\\| +101.25 \\|"));
  EXPECT_THAT(t, ::testing::ContainsRegex("standard error over the pairs \\(%\\) +\\| +1.75 \\|"));
  EXPECT_THAT(
      t, ::testing::ContainsRegex("with the true depth at the marks \\(%\\) +\\| +100.10 \\|"));
  const auto j = nlohmann::json::parse(FormatBenchJson({run}));
  EXPECT_NEAR(j[0]["fiducial_ratio_standard_error"], 0.0175, 1e-4);
  EXPECT_DOUBLE_EQ(j[0]["fiducial_scale_ratio_true_depth"], 1.001);
  ASSERT_EQ(j[0]["fiducial_pairs"].size(), 2u);
  EXPECT_DOUBLE_EQ(j[0]["fiducial_pairs"][1]["estimated_mm"], 19.9);
  EXPECT_EQ(j[0]["fiducial_pairs"][0]["views_b"], 5);
}

}  // namespace
}  // namespace perseus::pipeline

#include "perseus/pipeline/benchmark.h"

#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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
  int submerged = 0;
  for (const BenchSequence& seq : DefaultBenchSequences()) {
    EXPECT_EQ(BenchCameraPath("/data/" + seq.name, seq),
              "/data/" + seq.name + (seq.submerged ? "/camera_water.yaml" : "/camera.yaml"));
    submerged += seq.submerged;
  }
  EXPECT_EQ(submerged, 1);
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

#include "perseus/pipeline/benchmark.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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

}  // namespace
}  // namespace perseus::pipeline

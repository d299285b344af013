#include "perseus/sfm/sfm.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "perseus/eval/evaluate.h"
#include "perseus/eval/keyframe_views_io.h"
#include "perseus/geometry/umeyama.h"
#include "perseus/io/point_cloud_io.h"
#include "perseus/io/trajectory_io.h"
#include "perseus/registration/point_index.h"
#include "perseus/sfm/subprocess.h"
#include "perseus/sim/dataset.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/testing.h"

namespace perseus::sfm {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

bool InCi() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string(ci) == "true";
}

// A short simulated CAO sequence and one real COLMAP reconstruction of it, shared by the tests
// (COLMAP is the slow part: about 20 s for 36 frames on 2 cores). The frames are rendered with
// the "easy" difficulty: the realistic rendering has too little texture for SIFT (DESIGN §6:
// COLMAP cannot start a model there), and this test checks the conversion, not SIFT.
class SfmTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(fs::temp_directory_path() /
                           ("perseus_sfm_test_" + std::to_string(getpid())));
    sim::SimulatorOptions o;
    o.width = 256;
    o.height = 256;
    o.frames = 36;
    o.fps = 10;  // 0.4 mm between frames: enough baseline for triangulation
    o.difficulty = sim::Difficulty::kEasy;
    o.mesh_spacing_mm = 0.5;
    o.calib_images = 0;
    o.seed = 7;
    sim::WriteDataset(o, *dir_ + "/data");
    sequence_ = new sim::SimulatedSequence(sim::MakeSequence(o));
    colmap_ = new std::string(FindExecutable("colmap"));
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(*dir_, ec);
    delete dir_;
    delete sequence_;
    delete colmap_;
    delete summary_;
    delete error_;
  }

  static SfmOptions Options(const std::string& out) {
    SfmOptions o;
    o.input = *dir_ + "/data";
    o.camera_path = *dir_ + "/data/camera.yaml";
    o.segmentation = *dir_ + "/data/mask";
    o.gt_masks = *dir_ + "/data/mask";
    o.robot_log = *dir_ + "/data/robot.csv";
    o.handeye = *dir_ + "/data/handeye_gt.yaml";
    o.out_dir = out;
    o.preprocess.output_width = 192;
    o.preprocess.output_height = 192;
    o.overlap = 6;
    o.num_threads = 2;
    o.progress.stream = nullptr;
    return o;
  }

  // Runs the real COLMAP once (ctest runs each test in its own process, so only one test
  // does). Skips where COLMAP is not installed, except in CI (which installs it).
  void RequireColmap() {
    if (colmap_->empty()) {
      if (InCi()) FAIL() << "CI must have COLMAP (scripts/install_deps.sh all installs it)";
      GTEST_SKIP() << "colmap is not installed";
    }
    if (summary_ == nullptr) {
      summary_ = new std::optional<SfmSummary>();
      try {
        *summary_ = RunSfm(Options(*dir_ + "/out"));
      } catch (const Error& e) {
        error_ = new std::string(e.what());
      }
    }
    ASSERT_TRUE(error_ == nullptr) << *error_;
    ASSERT_TRUE(summary_->has_value());
  }

  // A stand-in for COLMAP: a shell script that logs `echo` and does `body`.
  static std::string FakeColmap(const std::string& dir, const std::string& body) {
    const std::string path = dir + "/colmap";
    std::ofstream(path) << "#!/bin/sh\nstep=$1; shift; out=''\n"
                           "while [ $# -gt 0 ]; do [ \"$1\" = --output_path ] && out=$2; shift; "
                           "done\necho \"fake colmap $step\"\n"
                        << body << "\n";
    ::chmod(path.c_str(), 0755);
    return path;
  }

  static std::string* dir_;
  static sim::SimulatedSequence* sequence_;
  static std::string* colmap_;
  static std::optional<SfmSummary>* summary_;
  static std::string* error_;
};
std::string* SfmTest::dir_ = nullptr;
sim::SimulatedSequence* SfmTest::sequence_ = nullptr;
std::string* SfmTest::colmap_ = nullptr;
std::optional<SfmSummary>* SfmTest::summary_ = nullptr;
std::string* SfmTest::error_ = nullptr;

TEST(SfmOptions, DefaultsAreValidOnceTheFoldersAreGiven) {
  SfmOptions o;
  o.input = "in";
  o.camera_path = "camera.yaml";
  o.out_dir = "out";
  EXPECT_NO_THROW(o.Validate());
  o.robot_log = "robot.csv";
  EXPECT_THROW(o.Validate(), InputError);
  EXPECT_EQ(ParseMatcher("exhaustive"), Matcher::kExhaustive);
  EXPECT_THROW(ParseMatcher("vocab"), InputError);
}

TEST_F(SfmTest, MatchesTheGroundTruthAfterSim3AlignmentAndIsScoredByEval) {
  RequireColmap();
  const SfmSummary& s = **summary_;
  const std::string out = *dir_ + "/out";
  EXPECT_EQ(s.frames, 36);
  EXPECT_GE(s.frames_registered, 32);
  EXPECT_EQ(s.frames_registered + static_cast<int>(s.unregistered.size()), s.frames);
  EXPECT_GT(s.points, 100u);
  EXPECT_TRUE(s.registered);
  for (const char* f : {"map.ply", "trajectory.tum", "unregistered.txt", "registration.yaml",
                        "timing.csv", "summary.json", "colmap.log", "keyframes/keyframes.json"}) {
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  }
  EXPECT_FALSE(fs::exists(out + "/colmap")) << "the workspace is removed by default";

  // Trajectory: Sim3-aligned to the ground truth (ct_from_cam), by time.
  const Trajectory est = ReadTum(out + "/trajectory.tum");
  ASSERT_EQ(static_cast<int>(est.size()), s.frames_registered);
  std::vector<Vec3> src, dst;
  for (const StampedPose& p : est.poses()) {
    const auto gt = sequence_->ct_from_cam.At(p.t_ns);
    ASSERT_TRUE(gt.has_value());
    src.push_back(p.pose.translation());
    dst.push_back(gt->translation());
  }
  const AlignmentResult a = AlignUmeyama(src, dst, /*with_scale=*/true);
  const double path_mm = sequence_->ct_from_cam.PathLength();
  EXPECT_LT(a.rmse, 0.15) << "trajectory RMSE after Sim3 alignment (mm), path " << path_mm;
  // With the robot log the map is already in mm: the alignment's scale is close to 1.
  EXPECT_NEAR(a.dst_from_src.scale(), 1.0, 0.05);

  // The sparse cloud after that alignment lies on the CT surface.
  const PointCloud map = ReadPly(out + "/map.ply");
  const PointIndex ct(ReadPly(*dir_ + "/data/ct_surface.ply").points);
  std::vector<float> d;
  for (const auto& p : map.points) {
    uint32_t idx;
    float d2;
    const Vec3 q = a.dst_from_src * p.cast<double>();
    ASSERT_TRUE(ct.Nearest(q.cast<float>(), &idx, &d2));
    d.push_back(std::sqrt(d2));
  }
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  // Measured 0.30 mm: the 0.5 mm CT mesh alone adds up to 0.25 mm to a point-to-point distance.
  EXPECT_LT(d[d.size() / 2], 0.5) << "median distance of the sparse points to the CT (mm)";
  std::printf(
      "sfm: %d/%d frames, %zu points, trajectory RMSE %.3f mm (path %.1f mm, scale %.4f), "
      "median cloud-to-CT %.3f mm, %.0f ms per frame\n",
      s.frames_registered, s.frames, s.points, a.rmse, path_mm, a.dst_from_src.scale(),
      d[d.size() / 2], s.ms_per_frame);

  // The output folder is scored by eval like a SLAM run folder.
  eval::RunInputs in = eval::RunInputsFromFolder("sfm", out);
  in.masks_dir = out + "/gt_masks";
  eval::ReferenceInputs ref_in;
  ref_in.ct_path = *dir_ + "/data/ct_surface.ply";
  ref_in.ct_target_path = *dir_ + "/data/ct_target.ply";
  ref_in.gt_trajectory_path = *dir_ + "/data/poses_gt.tum";
  eval::EvaluateOptions eo;
  eo.placement = eval::Placement::kTrajectory;
  const eval::RunEvaluation e = eval::EvaluateRun(in, eval::LoadReference(ref_in), eo);
  ASSERT_TRUE(e.map.has_value());
  EXPECT_LT(e.map->median_mm, 0.5);
  ASSERT_TRUE(e.timing.has_value());
  EXPECT_NEAR(e.timing->ms_per_frame_after_global_ba, (**summary_).ms_per_frame,
              0.05 * (**summary_).ms_per_frame);
  // Every registered frame is a keyframe view with its mask and sparse depth.
  const auto views = eval::ReadKeyframeViews(out + "/keyframes", out + "/masks");
  EXPECT_EQ(static_cast<int>(views.size()), (**summary_).frames_registered);
  if ((**summary_).target_points > 0) {
    ASSERT_TRUE(e.segmentation.has_value());
    EXPECT_GT(e.segmentation->precision, 0.7);
    std::printf("sfm: %zu target points, segmentation precision %.1f %%\n",
                (**summary_).target_points, 100 * e.segmentation->precision);
  }
  const auto j = nlohmann::json::parse(ReadTextFile(out + "/summary.json"));
  EXPECT_EQ(j["frames_registered"].get<int>(), (**summary_).frames_registered);
}

TEST_F(SfmTest, MissingColmapIsAClearInputError) {
  SfmOptions o = Options(testing::TempDir() + "/out");
  o.colmap = "/nonexistent/colmap";
  try {
    RunSfm(o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("apt-get install colmap"));
  }
  // PERSEUS_COLMAP names a binary that is not there; then no colmap on PATH at all.
  const std::string old_path = std::getenv("PATH") ? std::getenv("PATH") : "";
  ::setenv("PERSEUS_COLMAP", "perseus-no-such-colmap", 1);
  EXPECT_THROW(FindColmap(""), InputError);
  ::unsetenv("PERSEUS_COLMAP");
  ::setenv("PATH", testing::TempDir().c_str(), 1);
  try {
    FindColmap("");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("COLMAP is not installed"));
    EXPECT_THAT(e.what(), HasSubstr("apt-get install colmap"));
  }
  ::setenv("PATH", old_path.c_str(), 1);
  EXPECT_FALSE(fs::exists(o.out_dir));
}

TEST_F(SfmTest, AFailingColmapStepNamesTheStepAndTheLogAndLeavesNoOutput) {
  const std::string tmp = testing::TempDir();
  SfmOptions o = Options(tmp + "/out");
  o.colmap = FakeColmap(tmp, "[ \"$step\" = sequential_matcher ] && exit 3\nexit 0");
  try {
    RunSfm(o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("COLMAP sequential_matcher failed (exit code 3)"));
    EXPECT_THAT(e.what(), HasSubstr(o.out_dir + ".colmap.log"));
  }
  EXPECT_FALSE(fs::exists(o.out_dir));
  EXPECT_THAT(ReadTextFile(o.out_dir + ".colmap.log"), HasSubstr("fake colmap sequential_matcher"));
  for (const auto& e : fs::directory_iterator(tmp)) {
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();
  }
}

TEST_F(SfmTest, AModelWithFewerThanHalfOfTheFramesIsAnError) {
  const std::string tmp = testing::TempDir();
  SfmOptions o = Options(tmp + "/out");
  // The fake mapper builds one model; its text export registers 2 of the 36 frames.
  o.colmap = FakeColmap(
      tmp,
      "case $step in\n"
      "  mapper) mkdir -p \"$out/0\" ;;\n"
      "  model_converter) printf '1 PINHOLE 192 192 80 80 96 96\\n' > \"$out/cameras.txt\"\n"
      "    printf '1 1 0 0 0 0 0 0 1 000000.png\\n\\n2 1 0 0 0 0 0 1 1 000001.png\\n\\n' > "
      "\"$out/images.txt\"\n"
      "    : > \"$out/points3D.txt\" ;;\n"
      "esac\nexit 0");
  try {
    RunSfm(o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("registered only 2 of 36 frames"));
  }
  EXPECT_FALSE(fs::exists(o.out_dir));
}

TEST_F(SfmTest, AMapperWithoutAModelSaysSo) {
  const std::string tmp = testing::TempDir();
  SfmOptions o = Options(tmp + "/out");
  o.colmap = FakeColmap(tmp,
                        "[ \"$step\" = mapper ] && echo '  => No good initial image pair found.' "
                        "&& exit 1\nexit 0");
  try {
    RunSfm(o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("no initial image pair"));
  }
  EXPECT_FALSE(fs::exists(o.out_dir));
}

}  // namespace
}  // namespace perseus::sfm

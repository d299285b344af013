#include "perseus/pipeline/pipeline.h"

#include <filesystem>
#include <fstream>
#include <limits>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "perseus/camera/calibration_io.h"
#include "perseus/io/dataset.h"
#include "perseus/io/point_cloud_io.h"
#include "perseus/io/trajectory_io.h"
#include "perseus/io/transform_io.h"
#include "perseus/registration/point_index.h"
#include "perseus/sim/dataset.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/testing.h"

namespace perseus::pipeline {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// One short simulated CAO sequence shared by the tests of this file (rendering is the slow
// part).
class PipelineTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(fs::temp_directory_path() /
                           ("perseus_pipeline_test_" + std::to_string(getpid())));
    sim::SimulatorOptions o;
    o.width = 256;
    o.height = 256;
    o.frames = 90;
    o.mesh_spacing_mm = 0.5;
    o.calib_images = 0;
    o.seed = 7;
    sim::WriteDataset(o, *dir_ + "/data");
    sequence_ = new sim::SimulatedSequence(sim::MakeSequence(o));
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(*dir_, ec);
    delete dir_;
    delete sequence_;
  }

  PipelineOptions Options(const std::string& out) const {
    PipelineOptions o;
    o.input = *dir_ + "/data";
    o.camera_path = *dir_ + "/data/camera.yaml";
    o.segmentation = *dir_ + "/data/mask";
    o.depth = *dir_ + "/data/depth";
    o.mode = SlamMode::kRgbd;
    o.robot_log = *dir_ + "/data/robot.csv";
    o.handeye = *dir_ + "/data/handeye_gt.yaml";
    o.out_dir = out;
    o.preprocess.output_width = 192;
    o.preprocess.output_height = 192;
    o.slam.window = 12;
    o.slam.motion_threshold = 1.2;  // a 24×24 grid
    o.progress.stream = nullptr;
    return o;
  }

  static std::string* dir_;
  static sim::SimulatedSequence* sequence_;
};
std::string* PipelineTest::dir_ = nullptr;
sim::SimulatedSequence* PipelineTest::sequence_ = nullptr;

TEST_F(PipelineTest, RgbdRunWithRobotRegistrationTracksTheGroundTruth) {
  const std::string out = testing::TempDir() + "/run";
  PipelineOptions o = Options(out);
  o.gt_depth = *dir_ + "/data/depth";
  const RunSummary s = RunPipeline(o);
  EXPECT_EQ(s.frames, 90);
  // The keyframes' depth against the truth: the prior is the (uncorrupted) ground truth, so the
  // map keeps its scale and its depth is close both as estimated and after one global scale.
  EXPECT_LT(s.keyframe_depth_error, 0.05);
  EXPECT_LT(s.keyframe_depth_error_after_scale, 0.05);
  EXPECT_NEAR(s.depth_error_scale, 1.0, 0.03);
  // The live rate leaves out the work after the stream (global BA, keyframe segmentation, map).
  EXPECT_GT(s.live_fps, s.fps);
  EXPECT_GE(s.keyframes, 4);
  EXPECT_LE(s.frames_lost, 2);
  EXPECT_TRUE(s.registered);
  EXPECT_GT(s.robot_refinement_s, 0) << "the robot's positions joined a second global BA";
  EXPECT_GT(s.points, 1000u);
  EXPECT_GT(s.target_points, 0u);
  for (const char* f :
       {"map.ply", "target.ply", "trajectory.tum", "trajectory_corrected.tum", "registration.yaml",
        "scale_drift.csv", "timing.csv", "frames.csv", "summary.json", "keyframes/keyframes.json",
        "map.png", "keyframes.png", "map.html", "registration.png", "report.html"}) {
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  }
  // The 3D page: the map's layers and both camera paths, linked from the run's page.
  EXPECT_TRUE(s.viewer_written);
  const std::string page = ReadTextFile(out + "/map.html");
  EXPECT_THAT(page, HasSubstr("\"name\":\"tissue\""));
  EXPECT_THAT(page, HasSubstr("\"name\":\"camera path (keyframes)\""));
  EXPECT_THAT(page, HasSubstr("\"name\":\"robot-held camera\""));
  EXPECT_THAT(ReadTextFile(out + "/report.html"), HasSubstr("<a href=\"map.html\">"));
  // The map's picture: the points drawn, the tumour in its class colour among them.
  const cv::Mat picture = cv::imread(out + "/map.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(picture.empty());
  EXPECT_EQ(picture.size(), cv::Size(1600, 600));
  int white = 0, tumour = 0;
  for (auto it = picture.begin<cv::Vec3b>(); it != picture.end<cv::Vec3b>(); ++it) {
    white += *it == cv::Vec3b(255, 255, 255);
    tumour += *it == cv::Vec3b(64, 64, 255);  // class 1 of a folder of label maps (BGR)
  }
  EXPECT_LT(white, 0.9 * picture.total());
  EXPECT_GT(tumour, 100);
  // The trajectory is in the robot base frame, in mm: compare with the truth there, as SLAM
  // placed it with one similarity and with the scale drift against the robot removed.
  auto rmse_to_truth = [&](const Trajectory& est, int* n) {
    double sum_sq = 0;
    *n = 0;
    for (const StampedPose& gt : sequence_->ct_from_cam.poses()) {
      const auto p = est.At(gt.t_ns);
      if (!p) continue;
      const Vec3 truth = sequence_->base_from_ct * gt.pose.translation();
      sum_sq += (p->translation() - truth).squaredNorm();
      ++*n;
    }
    return std::sqrt(sum_sq / std::max(1, *n));
  };
  int n = 0;
  const double rmse = rmse_to_truth(ReadTum(out + "/trajectory.tum"), &n);
  ASSERT_GT(n, 85);
  EXPECT_LT(rmse, 1.5) << "trajectory RMSE in the robot frame (mm)";
  ASSERT_TRUE(s.scale_drift_corrected);
  EXPECT_LT(rmse_to_truth(ReadTum(out + "/trajectory_corrected.tum"), &n), rmse + 0.05);
  EXPECT_LE(s.scale_drift.rmse_after_mm, s.scale_drift.rmse_before_mm);
  EXPECT_GT(s.scale_drift.min_scale, 0.9);
  EXPECT_LT(s.scale_drift.max_scale, 1.1);
  // The registration fits: its residual is that of a working SLAM, and every keyframe is an
  // inlier. (The clock offset is not observable to a few ms over 12 mm of motion; the alignment
  // tests recover it on a longer synthetic path.)
  EXPECT_LT(s.registration.position_rmse_mm, 1.0);
  EXPECT_EQ(s.registration.num_inliers, s.registration.num_pairs);
  // Map points lie near the CT surface once carried into the CT frame.
  const PointCloud map = ReadPly(out + "/map.ply");
  const SE3 ct_from_base = sequence_->base_from_ct.Inverse();
  const PointIndex ct(ReadPly(*dir_ + "/data/ct_surface.ply").points);
  std::vector<float> d;
  for (size_t i = 0; i < map.size(); i += 10) {
    uint32_t idx;
    float d2;
    ASSERT_TRUE(ct.Nearest((ct_from_base * map.points[i].cast<double>()).cast<float>(), &idx, &d2));
    d.push_back(std::sqrt(d2));
  }
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  EXPECT_LT(d[d.size() / 2], 1.0) << "median distance of map points to the CT surface (mm)";
}

TEST_F(PipelineTest, KeyframeDepthErrorSeparatesShapeFromThePriorsScale) {
  // A prior 6% too deep: the map takes the prior's scale (RGB-D), so its depth is about 6% off
  // as estimated, and the error after one global scale shows the shape alone.
  PipelineOptions o = Options(testing::TempDir() + "/scaled");
  o.gt_depth = *dir_ + "/data/depth";
  o.prior_scale = 1.06;
  o.robot_log.clear();
  o.handeye.clear();
  const RunSummary s = RunPipeline(o);
  EXPECT_EQ(s.depth_kind, "measured") << "a folder of depth maps is a measurement";
  EXPECT_EQ(s.depth_source, o.depth);
  EXPECT_NEAR(s.keyframe_depth_error, 0.06, 0.02);
  EXPECT_LT(s.keyframe_depth_error_after_scale, 0.03);
  EXPECT_NEAR(s.depth_error_scale, 1.0 / 1.06, 0.02);
  // The same folder given as a model's predictions runs as one, and the map keeps the priors'
  // mean scale as well.
  o.depth_kind = slam::DepthPriorKind::kModel;
  o.out_dir = testing::TempDir() + "/scaled_model";
  const RunSummary m = RunPipeline(o);
  EXPECT_EQ(m.depth_kind, "model");
  EXPECT_THAT(ReadTextFile(o.out_dir + "/summary.json"), HasSubstr("\"depth_kind\": \"model\""));
  EXPECT_THAT(ReadTextFile(o.out_dir + "/summary.json"),
              HasSubstr("\"depth_source\": \"" + o.depth + "\""));
  EXPECT_LT(m.keyframe_depth_error_after_scale, 0.03);
  EXPECT_NEAR(m.depth_error_scale, 1.0 / 1.06, 0.02);
}

TEST_F(PipelineTest, ThreadedAndSequentialRunsGiveTheSameMap) {
  PipelineOptions seq = Options(testing::TempDir() + "/seq");
  PipelineOptions thr = Options(testing::TempDir() + "/thr");
  seq.robot_log.clear();
  seq.handeye.clear();
  thr.robot_log.clear();
  thr.handeye.clear();
  thr.threaded = true;
  thr.queue_capacity = 2;
  // The threaded run serves the live view as well (its keyframes segmented as they come) and
  // replays the video at its own rate (30 fps), as a live endoscope gives it: the map is the same.
  thr.live_view_port = 0;
  thr.realtime = true;
  RunPipeline(seq);
  const RunSummary live = RunPipeline(thr);
  EXPECT_THAT(live.live_view_url, ::testing::StartsWith("http://127.0.0.1:"));
  EXPECT_GE(live.live_view_maps, 2) << "the stream's keyframes, then the final map";
  EXPECT_LE(live.live_fps, 30.5) << "no faster than the video";
  EXPECT_GE(live.max_realtime_lag_ms, live.realtime_lag_ms);
  EXPECT_GE(live.realtime_lag_ms, 0.0);
  EXPECT_EQ(ReadTextFile(seq.out_dir + "/map.ply"), ReadTextFile(thr.out_dir + "/map.ply"));
  EXPECT_EQ(ReadTextFile(seq.out_dir + "/target.ply"), ReadTextFile(thr.out_dir + "/target.ply"));
  EXPECT_EQ(ReadTextFile(seq.out_dir + "/trajectory.tum"),
            ReadTextFile(thr.out_dir + "/trajectory.tum"));
}

TEST_F(PipelineTest, ARunThatFailsHalfWayLeavesNoOutput) {
  // A copy of the dataset whose frame 20 is corrupt.
  const std::string data = testing::TempDir() + "/broken";
  fs::copy(*dir_ + "/data", data, fs::copy_options::recursive);
  std::ofstream(data + "/rgb/000020.png", std::ios::trunc) << "not a png";
  PipelineOptions o = Options(testing::TempDir() + "/out");
  o.input = data;
  o.camera_path = data + "/camera.yaml";
  for (bool threaded : {false, true}) {
    o.threaded = threaded;
    EXPECT_THROW(RunPipeline(o), InputError);
    EXPECT_FALSE(fs::exists(o.out_dir));
    for (const auto& e : fs::directory_iterator(testing::TempDir())) {
      EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();
    }
  }
}

TEST_F(PipelineTest, BadInputsAreClearErrorsBeforeAnyWork) {
  const std::string tmp = testing::TempDir();
  auto error_of = [&](const PipelineOptions& o) -> std::string {
    try {
      RunPipeline(o);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  };
  // A robot log on a clock an hour away from the video.
  {
    std::ifstream in(*dir_ + "/data/robot.csv");
    std::ofstream shifted(tmp + "/late.csv");
    std::string line;
    std::getline(in, line);
    shifted << line << "\n";
    while (std::getline(in, line)) {
      const size_t comma = line.find(',');
      shifted << std::stoll(line.substr(0, comma)) + 3'600'000'000'000LL << line.substr(comma)
              << "\n";
    }
  }
  PipelineOptions o = Options(tmp + "/a");
  o.robot_log = tmp + "/late.csv";
  EXPECT_THAT(error_of(o), HasSubstr("does not overlap the video"));
  EXPECT_FALSE(fs::exists(o.out_dir));

  // A hand-eye file that is not rigid.
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(1, 1) = 1.5;
  WriteTransformYaml(tmp + "/scaled.yaml", "ee_from_cam", m);
  o = Options(tmp + "/b");
  o.handeye = tmp + "/scaled.yaml";
  EXPECT_THAT(error_of(o), HasSubstr("not a rigid transform"));

  // A camera file for frames of another size.
  o = Options(tmp + "/c");
  WriteCameraCalibration(tmp + "/small.yaml", PinholeCamera(100, 100, 50, 50, 49.5, 49.5));
  o.camera_path = tmp + "/small.yaml";
  EXPECT_THAT(error_of(o), HasSubstr("small.yaml"));

  o = Options(tmp + "/d");
  o.robot_log.clear();
  EXPECT_THAT(error_of(o), HasSubstr("--robot and --handeye go together"));

  // Label maps with a class the run was not told about: stopped before anything is written.
  const std::string masks = tmp + "/masks9";
  fs::create_directories(masks);
  for (const auto& e : fs::directory_iterator(*dir_ + "/data/mask")) {
    cv::Mat m = cv::imread(e.path().string(), cv::IMREAD_UNCHANGED);
    m.setTo(9, m > 0);
    cv::imwrite(masks + "/" + e.path().filename().string(), m);
  }
  o = Options(tmp + "/e");
  o.segmentation = masks;
  o.robot_log.clear();
  o.handeye.clear();
  EXPECT_THAT(error_of(o), HasSubstr("000000.png: label 9 found, but the card " + masks +
                                     " has only 6 classes"));
  EXPECT_FALSE(fs::exists(o.out_dir));

  o = Options(tmp + "/f");
  o.prior_holes = 1.0;
  EXPECT_THAT(error_of(o), HasSubstr("--prior-holes in [0, 1), found 0 / 1 / 1"));
  EXPECT_FALSE(fs::exists(o.out_dir));
}

TEST_F(PipelineTest, APriorWithNoiseAScaleErrorAndHolesStillGivesTheShape) {
  // The corrupted prior (5% smooth noise, 3% too deep) with a third of it missing in
  // blobs, as a depth sensor drops out: the map keeps the prior's scale and the shape.
  PipelineOptions o = Options(testing::TempDir() + "/holes");
  o.gt_depth = *dir_ + "/data/depth";
  o.prior_noise = 0.05;
  o.prior_scale = 1.03;
  o.prior_holes = 0.33;
  o.robot_log.clear();
  o.handeye.clear();
  const RunSummary s = RunPipeline(o);
  EXPECT_EQ(s.depth_kind, "measured");
  EXPECT_LE(s.frames_lost, 2);
  EXPECT_TRUE(s.depth_invalid_frames.empty()) << "two thirds of a prior is not nonsense";
  EXPECT_LT(s.keyframe_depth_error_after_scale, 0.05);
  EXPECT_NEAR(s.depth_error_scale, 1.0 / 1.03, 0.02);
}

// A depth "model" that returns nonsense for some frames (NaN, infinite, or nothing): those
// priors are dropped and counted, the run goes on and its map still lies on the surface.
TEST_F(PipelineTest, DepthPriorNonsenseIsSkippedAndReported) {
  const std::string depth = testing::TempDir() + "/depth";
  fs::copy(*dir_ + "/data/depth", depth);
  const std::vector<std::string> files = ListImages(depth);
  for (int i = 30; i < 60; ++i) {  // a third of the run: some of these frames become keyframes
    cv::Mat d = cv::imread(files[i], cv::IMREAD_UNCHANGED);
    const float bad = i % 3 == 0   ? std::numeric_limits<float>::quiet_NaN()
                      : i % 3 == 1 ? std::numeric_limits<float>::infinity()
                                   : 0.0f;
    d.setTo(bad);
    cv::imwrite(files[i], d);
  }
  // A few NaN pixels in an otherwise good frame are masked, not passed on.
  {
    cv::Mat d = cv::imread(files[70], cv::IMREAD_UNCHANGED);
    d(cv::Rect(100, 100, 20, 20)).setTo(std::numeric_limits<float>::quiet_NaN());
    cv::imwrite(files[70], d);
  }
  PipelineOptions o = Options(testing::TempDir() + "/run");
  o.depth = depth;
  // Without three.js the run writes no map.html and says so; nothing else changes.
  o.viewer.three_js_dir = testing::TempDir() + "/no-three-js";
  const RunSummary s = RunPipeline(o);
  EXPECT_FALSE(s.viewer_written);
  EXPECT_FALSE(fs::exists(o.out_dir + "/map.html"));
  EXPECT_THAT(::testing::PrintToString(s.warnings),
              HasSubstr("map.html not written: map viewer: three.js"));
  // The model runs only on the frames that become keyframes: the bad ones among those are
  // dropped and named, no others.
  EXPECT_LT(s.depth_frames, s.frames / 2);
  ASSERT_FALSE(s.depth_invalid_frames.empty());
  for (int64_t f : s.depth_invalid_frames) {
    EXPECT_GE(f, 30);
    EXPECT_LT(f, 60);
  }
  EXPECT_THAT(::testing::PrintToString(s.warnings),
              HasSubstr(fmt::format("mostly invalid in {} of {} keyframe(s) (frame {}",
                                    s.depth_invalid_frames.size(), s.depth_frames,
                                    s.depth_invalid_frames.front())));
  EXPECT_LE(s.frames_lost, 2);
  EXPECT_TRUE(s.registered);
  EXPECT_LT(s.registration.position_rmse_mm, 1.0);
  const PointCloud map = ReadPly(o.out_dir + "/map.ply");
  for (const Eigen::Vector3f& p : map.points) ASSERT_TRUE(p.allFinite());
  const std::string json = ReadTextFile(o.out_dir + "/summary.json");
  EXPECT_THAT(json, HasSubstr(fmt::format("\"depth_model_frames\": {}", s.depth_frames)));
  EXPECT_THAT(json, HasSubstr("\"depth_prior_dropped_frames\": ["));
}

// RGB mode's map takes its parallax and visibility test from map_in_rgb_mode, the rest from map.
TEST(PipelineOptions, RgbModeMapsWithItsOwnParallaxAndNoVisibilityTest) {
  PipelineOptions o;
  o.map.output_stride = 3;
  const mapping::SegmentedMapOptions rgbd = o.MapOptionsFor(SlamMode::kRgbd);
  EXPECT_DOUBLE_EQ(rgbd.min_parallax_deg, o.map.min_parallax_deg);
  EXPECT_GT(rgbd.visibility_neighbours, 0);
  const mapping::SegmentedMapOptions rgb = o.MapOptionsFor(SlamMode::kRgb);
  EXPECT_DOUBLE_EQ(rgb.min_parallax_deg, 3.0);
  EXPECT_EQ(rgb.visibility_neighbours, 0);
  EXPECT_EQ(rgb.output_stride, 3);
}

// RGB mode's SLAM corrects each cell's mean target and keeps wider of the other view's border
// (slam_in_rgb_mode); RGB-D keeps `slam`'s.
TEST(PipelineOptions, RgbModeSlamCorrectsTheCellMeans) {
  PipelineOptions o;
  o.slam.window = 17;
  EXPECT_FALSE(o.SlamOptionsFor(SlamMode::kRgbd).correspondence.cell_mean_correction);
  EXPECT_DOUBLE_EQ(o.SlamOptionsFor(SlamMode::kRgbd).correspondence.border_px,
                   o.slam.correspondence.border_px);
  const slam::SlamOptions rgb = o.SlamOptionsFor(SlamMode::kRgb);
  EXPECT_TRUE(rgb.correspondence.cell_mean_correction);
  EXPECT_DOUBLE_EQ(rgb.correspondence.border_px, 8.0);
  EXPECT_EQ(rgb.window, 17);
  o.slam.correspondence.cell_mean_correction = true;
  o.slam_in_rgb_mode.cell_mean_correction = false;
  EXPECT_TRUE(o.SlamOptionsFor(SlamMode::kRgbd).correspondence.cell_mean_correction);
  EXPECT_FALSE(o.SlamOptionsFor(SlamMode::kRgb).correspondence.cell_mean_correction);
}

}  // namespace
}  // namespace perseus::pipeline

#include "perseus/sim/dataset.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "perseus/camera/calibration_io.h"
#include "perseus/io/point_cloud_io.h"
#include "perseus/io/robot_log_io.h"
#include "perseus/io/trajectory_io.h"
#include "perseus/io/transform_io.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/testing.h"

namespace perseus::sim {
namespace {
namespace fs = std::filesystem;

SimulatorOptions SmallOptions() {
  SimulatorOptions o;
  o.width = 160;
  o.height = 120;
  o.frames = 8;
  o.mesh_spacing_mm = 0.6;
  o.calib_images = 2;
  return o;
}

TEST(SimulatorOptions, DefaultsAreValid) { EXPECT_TRUE(SimulatorOptions().Check()); }

TEST(Dataset, WritesEveryGroundTruthFile) {
  const std::string dir = testing::TempDir() + "/cao";
  SimulatorOptions o = SmallOptions();
  const DatasetSummary s = WriteDataset(o, dir);
  EXPECT_EQ(s.frames, 8);
  EXPECT_FALSE(fs::exists(dir + "/camera_water.yaml"));  // in air: one calibration
  EXPECT_GE(s.min_clearance_mm, 1.0);
  for (const char* f :
       {"meta.yaml", "camera.yaml", "timestamps.txt", "poses_gt.tum", "robot.csv",
        "handeye_gt.yaml", "ct_surface.ply", "ct_target.ply", "fiducials.csv", "rgb/000007.png",
        "depth/000007.tiff", "mask/000007.png", "calib/000001.png", "calib/cam_from_board.csv"}) {
    EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
  }
  EXPECT_EQ(ReadTum(dir + "/poses_gt.tum").size(), 8u);
  const Trajectory robot = ReadRobotLog(dir + "/robot.csv");
  EXPECT_GT(robot.size(), 20u);
  EXPECT_NEAR(ReadRigidTransformYaml(dir + "/handeye_gt.yaml", "ee_from_cam").translation().norm(),
              150.0, 8.0);
  const std::string fid = ReadTextFile(dir + "/fiducials.csv");
  EXPECT_EQ(std::count(fid.begin(), fid.end(), '\n'), 6);  // header + five pairs
  {
    // Every mark lies where the endoscope works: within 20 mm of a camera of the sequence.
    const Trajectory gt = ReadTum(dir + "/poses_gt.tum");
    std::istringstream in(fid);
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      std::vector<double> v;
      std::stringstream ls(line);
      for (std::string c; std::getline(ls, c, ',');) v.push_back(std::stod(c));
      ASSERT_EQ(v.size(), 8u) << line;
      for (const Vec3& mark : {Vec3(v[1], v[2], v[3]), Vec3(v[4], v[5], v[6])}) {
        double closest = 1e9;
        for (const StampedPose& p : gt.poses())
          closest = std::min(closest, (p.pose.translation() - mark).norm());
        EXPECT_LE(closest, 20.0) << line;
      }
      EXPECT_GE(v[7], 8.0);
      EXPECT_LE(v[7], 30.0);
    }
  }
  const CameraCalibration cal = ReadCameraCalibration(dir + "/camera.yaml");
  EXPECT_EQ(cal.camera->name(), "fisheye");
  EXPECT_EQ(cal.camera->width(), 160);
  const cv::Mat depth = cv::imread(dir + "/depth/000003.tiff", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(depth.type(), CV_32F);
  EXPECT_GT(cv::countNonZero(depth > 0), 3000);
  const PointCloud target = ReadPly(dir + "/ct_target.ply");
  ASSERT_FALSE(target.empty());
  EXPECT_EQ(target.labels.size(), target.size());
  EXPECT_EQ(target.normals.size(), target.size());
  for (uint8_t l : target.labels) ASSERT_EQ(l, 1);
  const std::string meta = ReadTextFile(dir + "/meta.yaml");
  for (const char* key : {"phantom: cao", "seed: 1", "units: mm", "clock_offset_ns", "base_from_ct",
                          "square_mm", "noise_translation_mm_per_axis"}) {
    EXPECT_NE(meta.find(key), std::string::npos) << key;
  }
  // No temporary folder is left beside the dataset.
  for (const auto& e : fs::directory_iterator(fs::path(dir).parent_path())) {
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos);
  }
}

TEST(Dataset, RobotLogWithTheHiddenHandEyeReproducesTheCameraPoses) {
  SimulatorOptions o = SmallOptions();
  o.frames = 30;
  const SimulatedSequence seq = MakeSequence(o);
  EXPECT_NEAR(seq.ee_from_cam.translation().norm(), 150.0, 8.0);
  EXPECT_LE(std::abs(seq.clock_offset_ns), 30'000'000);
  EXPECT_NE(seq.clock_offset_ns, 0);
  double sum_t = 0, sum_r = 0;
  int n = 0;
  for (const StampedPose& sp : seq.base_from_ee.poses()) {
    const auto cam = seq.ct_from_cam.At(sp.t_ns - seq.clock_offset_ns);
    if (!cam) continue;
    const SE3 predicted = seq.base_from_ct * *cam;
    const SE3 measured = sp.pose * seq.ee_from_cam;
    const SE3 err = predicted.Inverse() * measured;
    sum_t += (measured.translation() - predicted.translation()).norm();
    sum_r += err.RotationAngle() * 180 / M_PI;
    ++n;
  }
  ASSERT_GT(n, 80);  // 100 Hz over about a second
  // Noise: 0.15 mm per axis on the flange plus 0.06° per axis rotated over the 150 mm shaft.
  EXPECT_LT(sum_t / n, 0.6);
  EXPECT_GT(sum_t / n, 0.1);
  EXPECT_LT(sum_r / n, 0.2);
  // The log is at 100 Hz on its own clock.
  const auto& p = seq.base_from_ee.poses();
  EXPECT_EQ(p[1].t_ns - p[0].t_ns, 10'000'000);
}

std::string ReadBytes(const std::string& path) { return ReadTextFile(path); }

TEST(Dataset, SameSeedGivesByteIdenticalFiles) {
  const std::string a = testing::TempDir() + "/a", b = testing::TempDir() + "/b";
  SimulatorOptions o = SmallOptions();
  o.phantom = PhantomKind::kBph;
  o.submerged = true;
  o.frames = 3;
  WriteDataset(o, a);
  WriteDataset(o, b);
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), a).string();
    EXPECT_EQ(ReadBytes(e.path().string()), ReadBytes(b + "/" + rel)) << rel;
    ++files;
  }
  EXPECT_GT(files, 15);
  // Under water the dataset carries the calibration made under water too.
  const CameraCalibration air = ReadCameraCalibration(a + "/camera.yaml");
  const CameraCalibration water = ReadCameraCalibration(a + "/camera_water.yaml");
  EXPECT_NEAR(water.camera->fx() / air.camera->fx(), 1.33, 0.03);
}

TEST(Dataset, Png16DepthAndMotionBlurKeepTheGroundTruth) {
  const std::string a = testing::TempDir() + "/tiff", b = testing::TempDir() + "/png16";
  SimulatorOptions o = SmallOptions();
  o.frames = 2;
  o.calib_images = 0;
  WriteDataset(o, a);
  o.depth_png16 = true;
  o.motion_blur = true;
  WriteDataset(o, b);
  const cv::Mat d32 = cv::imread(a + "/depth/000001.tiff", cv::IMREAD_UNCHANGED);
  const cv::Mat d16 = cv::imread(b + "/depth/000001.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(d16.type(), CV_16U);
  cv::Mat back;
  d16.convertTo(back, CV_32F, o.depth_png16_scale);
  EXPECT_LE(cv::norm(back, d32, cv::NORM_INF), 0.5 * o.depth_png16_scale + 1e-4);
  EXPECT_NE(ReadTextFile(b + "/meta.yaml").find("depth_scale_mm: 0.01"), std::string::npos);
  // Motion blur changes the image only.
  EXPECT_EQ(ReadTextFile(a + "/mask/000001.png"), ReadTextFile(b + "/mask/000001.png"));
  EXPECT_NE(ReadTextFile(a + "/rgb/000001.png"), ReadTextFile(b + "/rgb/000001.png"));
}

TEST(Dataset, BadOptionsFailClearlyAndLeaveNothingBehind) {
  const std::string root = testing::TempDir();
  SimulatorOptions o = SmallOptions();
  o.frames = 0;
  EXPECT_THROW(WriteDataset(o, root + "/x"), InputError);
  o = SmallOptions();
  o.width = 8;
  EXPECT_THROW(WriteDataset(o, root + "/x"), InputError);
  EXPECT_FALSE(fs::exists(root + "/x"));
  // An output folder inside a file cannot be created.
  WriteTextFileAtomically(root + "/file", "x");
  EXPECT_THROW(WriteDataset(SmallOptions(), root + "/file/out"), InputError);
  // An existing dataset is not overwritten by accident.
  fs::create_directories(root + "/exists");
  EXPECT_THROW(WriteDataset(SmallOptions(), root + "/exists"), InputError);
  int entries = 0;
  for (const auto& e : fs::directory_iterator(root)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 2);  // "file" and "exists" only
  // An interrupted run removes its temporary folder.
  std::atomic<bool> cancel{true};
  SimulatorOptions c = SmallOptions();
  c.cancel = &cancel;
  EXPECT_THROW(WriteDataset(c, root + "/cancelled"), InputError);
  EXPECT_FALSE(fs::exists(root + "/cancelled"));
  entries = 0;
  for (const auto& e : fs::directory_iterator(root)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 2);
}

}  // namespace
}  // namespace perseus::sim

#include "perseus/eval/evaluate.h"

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "perseus/eval/keyframe_views_io.h"
#include "perseus/io/trajectory_io.h"
#include "perseus/io/transform_io.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/testing.h"

namespace perseus::eval {
namespace {

// A bumpy tube (mm) sampled at random; points with angle in [0, 1) rad are the "target".
PointCloud Tube(Rng& rng, int n, double radial_offset = 0.0) {
  PointCloud c;
  for (int i = 0; i < n; ++i) {
    const double a = rng.Uniform(0, 2 * M_PI), z = rng.Uniform(0, 40);
    const double r =
        8.0 + 1.2 * std::sin(3 * a + 0.3 * z) + 0.8 * std::cos(a - 0.5) * std::sin(z / 4);
    c.points.emplace_back((r + radial_offset) * std::cos(a) + 0.01 * z * z,
                          (r + radial_offset) * std::sin(a), z);
    c.labels.push_back(a < 1.0 ? 1 : 0);
  }
  return c;
}

PointCloud Target(const PointCloud& c) {
  PointCloud t;
  for (size_t i = 0; i < c.size(); ++i)
    if (c.labels[i] == 1) {
      t.points.push_back(c.points[i]);
      t.labels.push_back(1);
    }
  return t;
}

const Sim3 kCtFromSlam(40.0, Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Vec3(0, 1, 1).normalized())),
                       Vec3(5, 6, 7));

// Writes a run folder whose map is the CT surface (resampled, optionally 0.5 mm outside it) in
// SLAM units, with its registration, a trajectory and timings.
void WriteRun(const std::string& dir, Rng& rng, double offset, const Sim3& registration) {
  std::filesystem::create_directories(dir);
  const Sim3 slam_from_ct = kCtFromSlam.Inverse();
  PointCloud map = Tube(rng, 20000, offset);
  for (auto& p : map.points) p = (slam_from_ct * p.cast<double>()).cast<float>();
  WritePly(dir + "/map.ply", map);
  WritePly(dir + "/target.ply", Target(map));
  WriteTransformYaml(dir + "/registration.yaml", "ct_from_slam", registration.Matrix(),
                     {{"rmse", 0.1}});
  Trajectory traj;
  for (int i = 0; i < 30; ++i) {
    traj.Append(i * 40'000'000LL,
                slam_from_ct.TransformPose(
                    SE3(Eigen::Quaterniond::Identity(),
                        Vec3(3 * std::sin(0.3 * i), 3 * std::cos(0.3 * i), 1.0 * i))));
  }
  WriteTum(dir + "/trajectory.tum", traj);
  WriteTextFileAtomically(dir + "/timing.csv",
                          "frame,t_ns,phase,ms\n0,0,track,20\n1,1,track,30\n-1,0,global_ba,100\n");
}

struct Fixture {
  std::string root = testing::TempDir();
  Reference ref;
  Fixture() {
    Rng rng(7);
    ref.ct = Tube(rng, 100000);
    ref.ct_target = Target(ref.ct);
    Trajectory gt;
    for (int i = 0; i < 30; ++i)
      gt.Append(i * 40'000'000LL, SE3(Eigen::Quaterniond::Identity(),
                                      Vec3(3 * std::sin(0.3 * i), 3 * std::cos(0.3 * i), 1.0 * i)));
    ref.gt_trajectory = gt;
  }
};

TEST(Evaluate, DefaultOptionsAreValid) { EXPECT_TRUE(EvaluateOptions().Check()); }

TEST(Evaluate, KnownPlacementTwoRunsSideBySide) {
  Fixture f;
  Rng rng = testing::TestRng();
  WriteRun(f.root + "/exact", rng, 0.0, kCtFromSlam);
  WriteRun(f.root + "/offset", rng, 0.5, kCtFromSlam);
  EvaluateOptions options;
  options.out_dir = f.root + "/out";
  std::vector<RunEvaluation> runs;
  for (const char* name : {"exact", "offset"})
    runs.push_back(EvaluateRun(RunInputsFromFolder(name, f.root + "/" + name), f.ref, options));

  // The resampled surface: small distances (the CT spacing), full coverage of what it sees.
  EXPECT_LT(runs[0].map->median_mm, 0.1);
  EXPECT_GT(runs[0].map->coverage, 0.95);
  // 0.5 mm outside the wall (the bumps make the normal offset a little smaller).
  EXPECT_NEAR(runs[1].map->median_mm, 0.5, 0.06);
  EXPECT_GT(runs[1].map->chamfer_mm, runs[0].map->chamfer_mm + 0.3);
  ASSERT_TRUE(runs[0].target.has_value());
  EXPECT_LT(runs[0].target->median_mm, 0.1);
  EXPECT_NEAR(runs[0].ct_from_map.scale(), 40.0, 1e-6);
  ASSERT_TRUE(runs[0].trajectory.has_value());
  EXPECT_LT(runs[0].trajectory->ate_rmse, 1e-3);
  EXPECT_NEAR(runs[0].trajectory->alignment_scale, 40.0, 1e-3);
  ASSERT_TRUE(runs[0].timing.has_value());
  EXPECT_DOUBLE_EQ(runs[0].timing->ms_per_frame_before_global_ba, 25.0);
  EXPECT_DOUBLE_EQ(runs[0].timing->ms_per_frame_after_global_ba, 75.0);
  EXPECT_TRUE(runs[0].warnings.empty());

  const std::string table = FormatTable(runs);
  EXPECT_NE(table.find("| Metric"), std::string::npos) << table;
  EXPECT_NE(table.find("exact"), std::string::npos);
  EXPECT_NE(table.find("offset"), std::string::npos);
  EXPECT_NE(table.find("Chamfer distance (mm)"), std::string::npos);
  EXPECT_NE(table.find("75.0"), std::string::npos) << table;

  const nlohmann::json j = nlohmann::json::parse(FormatJson(runs, options));
  ASSERT_EQ(j["runs"].size(), 2u);
  EXPECT_DOUBLE_EQ(j["runs"][1]["map"]["median_mm"].get<double>(), runs[1].map->median_mm);
  EXPECT_EQ(j["heatmap_color_scale"]["max_mm"].get<double>(), 2.0);

  // Heat maps: a PLY coloured by distance and a PNG.
  const PointCloud heat = ReadPly(runs[1].heatmap_ply);
  EXPECT_EQ(heat.size(), 20000u);
  ASSERT_EQ(heat.colors.size(), heat.size());
  const cv::Mat png = cv::imread(runs[1].heatmap_png);
  EXPECT_EQ(png.cols, options.heatmap.width);
  EXPECT_EQ(png.rows, options.heatmap.height);
  // And in 3D: the map by distance, the CT and its target as layers that start hidden.
  ASSERT_FALSE(runs[1].heatmap_html.empty());
  const std::string page = ReadTextFile(runs[1].heatmap_html);
  EXPECT_NE(page.find("\"name\":\"CT surface\""), std::string::npos);
  EXPECT_NE(page.find("\"name\":\"CT target\""), std::string::npos);
  EXPECT_NE(page.find("\"visible\":false"), std::string::npos);
  EXPECT_EQ(j["runs"][1]["heatmap"]["html"], runs[1].heatmap_html);
}

TEST(Evaluate, SegmentationPrecisionFromTheRunsKeyframes) {
  Fixture f;
  Rng rng = testing::TestRng();
  const std::string dir = f.root + "/run";
  WriteRun(dir, rng, 0.0, kCtFromSlam);
  // One keyframe looking at the tube from the side (CT frame), its mask painted where the target
  // points land, and a second one whose mask is empty: precision 1/2 overall.
  Mat3 R;
  R.col(0) = Vec3(0, -1, 0);
  R.col(1) = Vec3(0, 0, -1);
  R.col(2) = Vec3(1, 0, 0);
  const SE3 ct_from_cam(Eigen::Quaterniond(R), Vec3(-60, 0, 20));
  const SE3 map_from_cam = kCtFromSlam.Inverse().TransformPose(ct_from_cam);
  const PinholeCamera cam(320, 240, 300, 300, 159.5, 119.5);
  const PointCloud target = ReadPly(dir + "/target.ply");
  cv::Mat mask(240, 320, CV_8U, cv::Scalar(0));
  for (const auto& p : target.points) {
    Vec2 px;
    if (cam.Project(map_from_cam.Inverse() * p.cast<double>(), &px)) {
      cv::circle(
          mask,
          cv::Point(static_cast<int>(std::lround(px.x())), static_cast<int>(std::lround(px.y()))),
          2, cv::Scalar(1), -1);
    }
  }
  const std::vector<KeyframeView> views = {
      {0, map_from_cam, cam, mask, cv::Mat()},
      {40'000'000, map_from_cam, cam, cv::Mat(240, 320, CV_8U, cv::Scalar(0)), cv::Mat()}};
  WriteKeyframeViews(dir + "/keyframes", dir + "/masks", views, {0, 1});
  const RunInputs in = RunInputsFromFolder("run", dir);
  EXPECT_EQ(in.keyframes_dir, dir + "/keyframes");
  const RunEvaluation ev = EvaluateRun(in, f.ref, EvaluateOptions());
  ASSERT_TRUE(ev.segmentation.has_value());
  EXPECT_DOUBLE_EQ(ev.segmentation->precision, 0.5);
  ASSERT_EQ(ev.segmentation->per_keyframe.size(), 2u);
  EXPECT_DOUBLE_EQ(ev.segmentation->per_keyframe[0].precision(), 1.0);
  EXPECT_NE(FormatTable({ev}).find("50.00"), std::string::npos) << FormatTable({ev});
  // Both keyframes look at the tube from one side: they see about the near half of its wall, all
  // of which the map (the CT resampled) covers.
  ASSERT_TRUE(ev.in_view.has_value());
  EXPECT_EQ(ev.in_view->keyframes, 2);
  EXPECT_GT(ev.in_view->share, 0.35);
  EXPECT_LT(ev.in_view->share, 0.55);
  EXPECT_GT(ev.in_view->coverage, 0.99);
  EXPECT_GT(ev.in_view->target_share, 0.0);
  EXPECT_NE(FormatTable({ev}).find("Surface in view of the keyframes"), std::string::npos);
  EXPECT_DOUBLE_EQ(
      nlohmann::json::parse(FormatJson({ev}, EvaluateOptions()))["runs"][0]["in_view"]["share"]
          .get<double>(),
      ev.in_view->share);
}

TEST(Evaluate, IcpRecoversFromARoughRegistration) {
  Fixture f;
  Rng rng = testing::TestRng();
  const Sim3 rough =
      Sim3(1.04, Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Vec3::UnitX())), Vec3(1.5, -1, 1)) *
      kCtFromSlam;
  WriteRun(f.root + "/run", rng, 0.0, rough);
  EvaluateOptions options;
  options.placement = Placement::kKnown;
  const RunEvaluation known =
      EvaluateRun(RunInputsFromFolder("run", f.root + "/run"), f.ref, options);
  options.placement = Placement::kIcp;
  const RunEvaluation icp =
      EvaluateRun(RunInputsFromFolder("run", f.root + "/run"), f.ref, options);
  ASSERT_TRUE(icp.icp.has_value());
  EXPECT_TRUE(icp.icp->IsUsable());
  EXPECT_GT(known.map->median_mm, 0.5);
  EXPECT_LT(icp.map->median_mm, 0.1);
  EXPECT_NEAR(icp.ct_from_map.scale(), 40.0, 0.04);

  // Without a registration: placed by the trajectory (exact here), and ICP from there.
  RunInputs no_reg = RunInputsFromFolder("run", f.root + "/run");
  no_reg.registration_path.clear();
  options.placement = Placement::kTrajectory;
  const RunEvaluation by_traj = EvaluateRun(no_reg, f.ref, options);
  EXPECT_NEAR(by_traj.ct_from_map.scale(), 40.0, 1e-6);
  EXPECT_LT(by_traj.map->median_mm, 0.1);
  options.placement = Placement::kIcp;
  const RunEvaluation icp_traj = EvaluateRun(no_reg, f.ref, options);
  EXPECT_EQ(icp_traj.placement, "icp (from the trajectory alignment)");
  EXPECT_LT(icp_traj.map->median_mm, 0.1);
}

TEST(Evaluate, BadInputsAreClearErrors) {
  Fixture f;
  Rng rng = testing::TestRng();
  WriteRun(f.root + "/run", rng, 0.0, kCtFromSlam);
  EvaluateOptions options;
  RunInputs in = RunInputsFromFolder("run", f.root + "/run");

  // A corrupt PLY.
  WriteTextFileAtomically(f.root + "/run/bad.ply", "ply\nformat binary_little_endian 1.0\nelement");
  in.map_path = f.root + "/run/bad.ply";
  EXPECT_THROW(EvaluateRun(in, f.ref, options), InputError);

  // An empty cloud.
  WritePly(f.root + "/run/empty.ply", PointCloud());
  in.map_path = f.root + "/run/empty.ply";
  try {
    EvaluateRun(in, f.ref, options);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no points"), std::string::npos) << e.what();
  }

  // Trajectories that do not overlap in time.
  in = RunInputsFromFolder("run", f.root + "/run");
  Trajectory late;
  for (int i = 0; i < 5; ++i) late.Append(1'000'000'000'000LL + i, SE3());
  WriteTum(f.root + "/run/trajectory.tum", late);
  EXPECT_THROW(EvaluateRun(in, f.ref, options), InputError);

  // Units off by 1000: a registration that leaves the map in metres.
  in = RunInputsFromFolder("run", f.root + "/run");
  in.trajectory_path.clear();
  WriteTransformYaml(
      f.root + "/run/registration.yaml", "ct_from_slam",
      Sim3(kCtFromSlam.scale() / 1000, kCtFromSlam.rotation(), kCtFromSlam.translation() / 1000)
          .Matrix());
  const RunEvaluation metres = EvaluateRun(in, f.ref, options);
  ASSERT_FALSE(metres.warnings.empty());
  EXPECT_NE(metres.warnings[0].find("scale looks wrong"), std::string::npos);

  // A missing run folder or map.
  EXPECT_THROW(RunInputsFromFolder("x", f.root + "/nothing"), InputError);
}

}  // namespace
}  // namespace perseus::eval

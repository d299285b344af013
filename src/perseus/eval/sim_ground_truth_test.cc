// The metrics on a simulated sequence's ground truth: back-projecting the exact depth maps with
// the true camera and poses must land on the CT surface the simulator wrote.
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "perseus/camera/calibration_io.h"
#include "perseus/eval/placement.h"
#include "perseus/eval/surface_metrics.h"
#include "perseus/io/trajectory_io.h"
#include "perseus/sim/dataset.h"
#include "perseus/util/testing.h"

namespace perseus::eval {
namespace {

TEST(SimGroundTruth, BackProjectedDepthLiesOnTheCtSurface) {
  sim::SimulatorOptions options;
  options.frames = 6;
  options.width = 160;
  options.height = 120;
  options.calib_images = 0;
  options.difficulty = sim::Difficulty::kEasy;
  const std::string dir = testing::TempDir() + "/seq";
  sim::WriteDataset(options, dir);

  const CameraCalibration calib = ReadCameraCalibration(dir + "/camera.yaml");
  const Trajectory ct_from_cam = ReadTum(dir + "/poses_gt.tum");
  ASSERT_EQ(ct_from_cam.size(), static_cast<size_t>(options.frames));
  PointCloud cloud;
  for (int i = 0; i < options.frames; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "/depth/%06d.tiff", i);
    const cv::Mat depth = cv::imread(dir + name, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(depth.type(), CV_32FC1) << name;
    const SE3& pose = ct_from_cam.poses()[i].pose;
    for (int v = 0; v < depth.rows; ++v) {
      for (int u = 0; u < depth.cols; ++u) {
        const float z = depth.at<float>(v, u);
        Eigen::Vector3d ray;
        if (!(z > 0) || !calib.camera->Unproject(Vec2(u, v), &ray) || ray.z() < 1e-3) continue;
        cloud.points.push_back((pose * (ray / ray.z() * z)).cast<float>());
      }
    }
  }
  ASSERT_GT(cloud.size(), 10000u);
  const PointCloud ct = ReadPly(dir + "/ct_surface.ply");
  ASSERT_EQ(ct.normals.size(), ct.size());

  // Point-to-plane: the distance to the CT surface itself, not to its vertices (0.25 mm apart).
  SurfaceMetricsOptions plane;
  plane.point_to_plane = true;
  const SurfaceMetrics m = ComputeSurfaceMetrics(cloud, ct, plane);
  EXPECT_LT(m.chamfer_mm, 0.05);
  EXPECT_LT(m.median_mm, 0.05);
  EXPECT_TRUE(m.warnings.empty());
  // Point-to-point is bounded by the vertex spacing.
  const SurfaceMetrics p2p = ComputeSurfaceMetrics(cloud, ct);
  EXPECT_LT(p2p.chamfer_mm, 0.5 * options.mesh_spacing_mm);
  std::printf(
      "ground-truth depth vs ct_surface.ply: %zu points, Chamfer %.4f mm point-to-plane, "
      "%.4f mm point-to-point, median %.4f / %.4f mm, coverage %.1f%%\n",
      cloud.size(), m.chamfer_mm, p2p.chamfer_mm, m.median_mm, p2p.median_mm, 100 * m.coverage);
}

}  // namespace
}  // namespace perseus::eval

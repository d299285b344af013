// The metrics on a simulated sequence's ground truth: back-projecting the exact depth maps with
// the true camera and poses must land on the CT surface the simulator wrote.
#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "perseus/camera/calibration_io.h"
#include "perseus/eval/placement.h"
#include "perseus/eval/surface_in_view.h"
#include "perseus/eval/surface_metrics.h"
#include "perseus/io/trajectory_io.h"
#include "perseus/sim/dataset.h"

namespace perseus::eval {
namespace {

// One short easy sequence for every test here (rendering it is most of their time).
class SimGroundTruth : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    options_.frames = 6;
    options_.width = 160;
    options_.height = 120;
    options_.calib_images = 0;
    options_.difficulty = sim::Difficulty::kEasy;
    dir_ = (std::filesystem::temp_directory_path() /
            ("perseus_sim_ground_truth_" + std::to_string(::getpid())))
               .string();
    sim::WriteDataset(options_, dir_);
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }
  static sim::SimulatorOptions options_;
  static std::string dir_;
};
sim::SimulatorOptions SimGroundTruth::options_;
std::string SimGroundTruth::dir_;

TEST_F(SimGroundTruth, BackProjectedDepthLiesOnTheCtSurface) {
  const sim::SimulatorOptions& options = options_;
  const std::string& dir = dir_;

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

TEST_F(SimGroundTruth, SurfaceInViewAgreesWithTheRenderedDepth) {
  const sim::SimulatorOptions& options = options_;
  const std::string& dir = dir_;
  const CameraCalibration calib = ReadCameraCalibration(dir + "/camera.yaml");
  const Trajectory ct_from_cam = ReadTum(dir + "/poses_gt.tum");
  const PointCloud ct = ReadPly(dir + "/ct_surface.ply");

  // A 90° pinhole view inside the fisheye's; a CT point is in view by the renderer when it falls
  // in that view and the rendered depth at its fisheye pixel is its own.
  const PinholeCamera pinhole(96, 96, 48, 48, 47.5, 47.5);
  std::vector<CameraView> views;
  std::vector<uint8_t> rendered(ct.size(), 0);
  for (int i = 0; i < options.frames; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "/depth/%06d.tiff", i);
    const cv::Mat depth = cv::imread(dir + name, cv::IMREAD_UNCHANGED);
    const SE3& pose = ct_from_cam.poses()[i].pose;
    views.push_back({pinhole, pose});
    const SE3 cam_from_ct = pose.Inverse();
    for (size_t k = 0; k < ct.size(); ++k) {
      const Vec3 p = cam_from_ct * ct.points[k].cast<double>();
      if (p.z() < 0.1) continue;
      const double u = 48 * p.x() / p.z() + 47.5, v = 48 * p.y() / p.z() + 47.5;
      if (std::lround(u) < 0 || std::lround(v) < 0 || std::lround(u) >= 96 || std::lround(v) >= 96)
        continue;
      Vec2 px;
      if (!calib.camera->Project(p, &px)) continue;
      const int x = static_cast<int>(std::lround(px.x())),
                y = static_cast<int>(std::lround(px.y()));
      if (x < 0 || y < 0 || x >= depth.cols || y >= depth.rows) continue;
      const float d = depth.at<float>(y, x);
      if (d > 0 && std::abs(d - p.z()) < 0.03 * p.z() + 0.15) rendered[k] = 1;
    }
  }
  SurfaceInViewOptions full;  // a 96-pixel view: its own resolution
  full.zbuffer_resolution = 1;
  const std::vector<uint8_t> seen = CtPointsInView(ct, views, full);
  size_t n_rendered = 0, n_seen = 0, both = 0;
  for (size_t k = 0; k < ct.size(); ++k) {
    n_rendered += rendered[k];
    n_seen += seen[k];
    both += rendered[k] && seen[k];
  }
  ASSERT_GT(n_rendered, 1000u);
  // The same points, to within the pixels along silhouettes and grazing walls.
  EXPECT_NEAR(static_cast<double>(n_seen) / n_rendered, 1.0, 0.03);
  EXPECT_GT(static_cast<double>(both) / std::max(n_seen, n_rendered), 0.94);
  std::printf("in view: %zu CT points by the rendered depth, %zu by the z-buffer, %zu both\n",
              n_rendered, n_seen, both);
}

}  // namespace
}  // namespace perseus::eval

#include "perseus/sim/renderer.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "perseus/sim/camera_path.h"
#include "perseus/util/check.h"

namespace perseus::sim {
namespace {

SE3 PoseAt(const Phantom& ph, double s, double yaw = 0.0) {
  const PathSample p = ph.PathAt(s);
  Eigen::Matrix3d R;
  R.col(0) = p.lateral;
  R.col(1) = p.tangent.cross(p.lateral);
  R.col(2) = p.tangent;
  return SE3(Mat3(R * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix()),
             p.position);
}

// Back-projects every valid depth pixel with the pose and measures its distance to the mesh and
// whether its label is the label of the closest triangle.
void CheckGroundTruth(const Phantom& ph, const Renderer& r, const SE3& ct_from_cam,
                      const RenderedFrame& f) {
  int valid = 0, label_mismatch = 0;
  double max_dist = 0;
  for (int y = 0; y < f.depth.rows; ++y) {
    for (int x = 0; x < f.depth.cols; ++x) {
      const float z = f.depth.at<float>(y, x);
      if (z <= 0) {
        EXPECT_EQ(f.labels.at<uint8_t>(y, x), 0);
        continue;
      }
      ++valid;
      const Eigen::Vector3f ray = r.Ray(x, y);
      const Eigen::Vector3d p_cam = (ray * (z / ray.z())).cast<double>();
      const ClosestPointResult c = r.surface().ClosestPoint(ct_from_cam * p_cam);
      max_dist = std::max(max_dist, c.distance);
      if (ph.triangle_labels[c.prim] != f.labels.at<uint8_t>(y, x)) ++label_mismatch;
    }
  }
  EXPECT_GT(valid, f.depth.total() / 3);
  EXPECT_LT(max_dist, 0.02);
  // Pixels exactly on an edge between differently labelled triangles may pick either one.
  EXPECT_LT(label_mismatch, valid / 500 + 2);
}

TEST(RenderOptions, DefaultsAndPresetsAreValid) {
  EXPECT_TRUE(RenderOptions().Check());
  for (Difficulty d : {Difficulty::kEasy, Difficulty::kReal, Difficulty::kHard}) {
    EXPECT_TRUE(RenderOptionsForDifficulty(d).Check());
    EXPECT_EQ(ParseDifficulty(DifficultyName(d)), d);
  }
  EXPECT_THROW(ParseDifficulty("medium"), InputError);
}

TEST(Renderer, CaoDepthLiesOnTheSurfaceAndLabelsMatchTheGeometry) {
  const Phantom ph = MakeCaoPhantom(11, 0.6);
  const Renderer r(ph, MakeEndoscopeCamera(160, 120), RenderOptions());
  // Looking at the tumour from in front of it.
  const SE3 pose = PoseAt(ph, ph.parameters.at("tumour_z_mm") - 18.0);
  const RenderedFrame f = r.Render(pose, 1);
  CheckGroundTruth(ph, r, pose, f);
  EXPECT_GT(cv::countNonZero(f.labels == 1), 100);  // the tumour is in view
}

TEST(Renderer, BphDepthAndLabelsIncludingUnderWater) {
  const Phantom ph = MakeBphPhantom(12, 0.6);
  for (bool submerged : {false, true}) {
    RenderOptions o;
    o.submerged = submerged;
    const Renderer r(ph, MakeEndoscopeCamera(160, 120), o);
    const SE3 pose = PoseAt(ph, ph.explore_start_mm + 12.0);
    const RenderedFrame f = r.Render(pose, 2, 0.5);
    CheckGroundTruth(ph, r, pose, f);
    EXPECT_GT(cv::countNonZero(f.labels == 1), 50);
    EXPECT_GT(cv::countNonZero(f.labels == 2), 50);
  }
}

TEST(Renderer, BlackOutsideTheApertureAndWideFieldOfView) {
  const Phantom ph = MakeCaoPhantom(1, 0.8);
  const FisheyeCamera cam = MakeEndoscopeCamera(160, 120);
  const Renderer r(ph, cam, RenderOptions());
  const RenderedFrame f = r.Render(PoseAt(ph, 20), 3);
  EXPECT_EQ(f.image.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(f.image.at<cv::Vec3b>(119, 159), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(f.depth.at<float>(0, 0), 0.f);
  // The aperture rim sees 60° off the axis.
  Eigen::Vector3d b;
  ASSERT_TRUE(cam.Unproject(Vec2(cam.cx() + r.aperture_radius_px(), cam.cy()), &b));
  EXPECT_NEAR(std::acos(b.z()) * 180 / M_PI, 60.0, 0.5);
}

TEST(Renderer, DeterministicAndNoiseSeedOnlyChangesTheImage) {
  const Phantom ph = MakeBphPhantom(2, 0.8);
  const Renderer r(ph, MakeEndoscopeCamera(160, 120), RenderOptions());
  const SE3 pose = PoseAt(ph, ph.explore_start_mm + 5);
  const RenderedFrame a = r.Render(pose, 7), b = r.Render(pose, 7), c = r.Render(pose, 8);
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.depth, b.depth, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a.image, c.image, cv::NORM_L1), 0.0);
  EXPECT_EQ(cv::norm(a.depth, c.depth, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.labels, c.labels, cv::NORM_INF), 0.0);
}

// High-frequency content (variance of the Laplacian inside the aperture).
double Sharpness(const cv::Mat& bgr) {
  cv::Mat g, lap;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  cv::Laplacian(g, lap, CV_32F);
  cv::Mat mask = g > 3;
  cv::erode(mask, mask, cv::Mat(), cv::Point(-1, -1), 3);
  cv::Scalar mean, stddev;
  cv::meanStdDev(lap, mean, stddev, mask);
  return stddev[0];
}

TEST(Renderer, DifficultyScalesDetailAndHighlights) {
  const Phantom ph = MakeCaoPhantom(5, 0.5);
  const FisheyeCamera cam = MakeEndoscopeCamera(320, 240);
  // Looking sideways at the wall: texture, not the lumen's silhouette, fills the view.
  const SE3 pose = PoseAt(ph, 30, 1.0);
  RenderOptions o[3];
  double sharp[3], saturated[3];
  for (int k = 0; k < 3; ++k) {
    o[k] = RenderOptionsForDifficulty(static_cast<Difficulty>(k));
    RenderOptions matte = o[k];
    matte.specular = 0;
    matte.shot_noise = matte.read_noise = 0;
    matte.jpeg_quality = 0;
    sharp[k] = Sharpness(Renderer(ph, cam, matte).Render(pose, 1).image);
    const RenderedFrame f = Renderer(ph, cam, o[k]).Render(pose, 1);
    cv::Mat grey;
    cv::cvtColor(f.image, grey, cv::COLOR_BGR2GRAY);
    saturated[k] = cv::countNonZero(grey >= 250);
    std::printf("difficulty %d: sharpness %.2f, saturated %.0f px\n", k, sharp[k], saturated[k]);
  }
  EXPECT_GT(sharp[0], 1.5 * sharp[1]);
  EXPECT_GT(sharp[1], sharp[2]);
  EXPECT_LT(saturated[0], saturated[1]);
  EXPECT_LT(saturated[1], saturated[2]);
}

TEST(Renderer, EffectiveSubmergedCameraDescribesTheRefractedRays) {
  const FisheyeCamera air = MakeEndoscopeCamera(320, 240);
  const FisheyeCamera eff = EffectiveSubmergedCamera(air, 1.333);
  EXPECT_NEAR(eff.fx() / air.fx(), 1.333, 0.02);
  const Phantom ph = MakeBphPhantom(1, 1.0);
  RenderOptions o;
  o.submerged = true;
  const Renderer r(ph, air, o);
  double worst = 0;
  for (int y = 20; y < 220; y += 20) {
    for (int x = 60; x < 260; x += 20) {
      const Eigen::Vector3f ray = r.Ray(x, y);
      if (ray.isZero()) continue;
      Vec2 px;
      ASSERT_TRUE(eff.Project(ray.cast<double>(), &px));
      worst = std::max(worst, (px - Vec2(x, y)).norm());
    }
  }
  EXPECT_LT(worst, 0.5);
}

}  // namespace
}  // namespace perseus::sim

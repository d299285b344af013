#include "perseus/camera/camera_model.h"

#include <cmath>
#include <functional>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "perseus/geometry/numerical_derivative.h"
#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus {
namespace {

// A wide-angle endoscope lens at 640×480 (about 120° field of view).
FisheyeCamera EndoscopeFisheye() {
  return FisheyeCamera(640, 480, 260.0, 262.0, 321.5, 238.7,
                       Eigen::Vector4d(-0.032, 0.0071, -0.0043, 0.0009));
}

PinholeCamera DistortedPinhole() {
  Eigen::Matrix<double, 5, 1> d;
  d << -0.21, 0.048, 0.0012, -0.0007, -0.004;
  return PinholeCamera(640, 480, 410.0, 408.0, 318.0, 243.0, d);
}

// Points on rays spread over the field of view up to max_angle, at depths 5..80 (mm).
std::vector<Eigen::Vector3d> PointsInView(Rng& rng, double max_angle, int n) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) {
    const double theta = max_angle * std::sqrt(rng.Uniform());
    const double phi = rng.Uniform(0, 2 * M_PI);
    const double depth = rng.Uniform(5, 80);
    pts.emplace_back(depth * std::sin(theta) * std::cos(phi),
                     depth * std::sin(theta) * std::sin(phi), depth * std::cos(theta));
  }
  return pts;
}

TEST(FisheyeCamera, MatchesOpenCvFisheyeProjectPoints) {
  Rng rng = testing::TestRng();
  const FisheyeCamera cam = EndoscopeFisheye();
  const auto pts = PointsInView(rng, 60.0 * M_PI / 180.0, 2000);
  std::vector<cv::Point3d> cv_pts;
  for (const auto& p : pts) cv_pts.emplace_back(p.x(), p.y(), p.z());
  std::vector<cv::Point2d> cv_px;
  const cv::Matx33d K(cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1);
  const cv::Vec4d D(cam.distortion()[0], cam.distortion()[1], cam.distortion()[2],
                    cam.distortion()[3]);
  cv::fisheye::projectPoints(cv_pts, cv_px, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D);
  double worst = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    Vec2 px;
    ASSERT_TRUE(cam.Project(pts[i], &px));
    worst = std::max(worst, (px - Vec2(cv_px[i].x, cv_px[i].y)).norm());
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(PinholeCamera, MatchesOpenCvProjectPoints) {
  Rng rng = testing::TestRng();
  const PinholeCamera cam = DistortedPinhole();
  const auto pts = PointsInView(rng, 35.0 * M_PI / 180.0, 2000);
  std::vector<cv::Point3d> cv_pts;
  for (const auto& p : pts) cv_pts.emplace_back(p.x(), p.y(), p.z());
  std::vector<cv::Point2d> cv_px;
  const cv::Matx33d K(cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1);
  const Eigen::VectorXd dist = cam.distortion();
  std::vector<double> D(dist.data(), dist.data() + dist.size());
  cv::projectPoints(cv_pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, cv_px);
  double worst = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    Vec2 px;
    ASSERT_TRUE(cam.Project(pts[i], &px));
    worst = std::max(worst, (px - Vec2(cv_px[i].x, cv_px[i].y)).norm());
  }
  EXPECT_LT(worst, 1e-6);
}

void ExpectUnprojectInvertsProject(const CameraModel& cam, double max_angle) {
  Rng rng = testing::TestRng();
  for (const auto& p : PointsInView(rng, max_angle, 1000)) {
    Vec2 px;
    ASSERT_TRUE(cam.Project(p, &px));
    Eigen::Vector3d bearing;
    ASSERT_TRUE(cam.Unproject(px, &bearing)) << px.transpose();
    EXPECT_NEAR(bearing.norm(), 1.0, 1e-12);
    EXPECT_LT((bearing - p.normalized()).norm(), 1e-9) << p.transpose();
  }
}

TEST(FisheyeCamera, UnprojectInvertsProjectOverWholeFieldOfView) {
  ExpectUnprojectInvertsProject(EndoscopeFisheye(), 75.0 * M_PI / 180.0);
}

TEST(PinholeCamera, UnprojectInvertsProject) {
  ExpectUnprojectInvertsProject(DistortedPinhole(), 35.0 * M_PI / 180.0);
  ExpectUnprojectInvertsProject(PinholeCamera(384, 384, 200, 200, 191.5, 191.5),
                                40.0 * M_PI / 180.0);
}

void ExpectJacobianMatchesNumerical(const CameraModel& cam, double max_angle) {
  Rng rng = testing::TestRng();
  auto pts = PointsInView(rng, max_angle, 300);
  pts.emplace_back(0, 0, 10);     // on the axis
  pts.emplace_back(1e-7, 0, 10);  // next to it
  for (const auto& p : pts) {
    Vec2 px;
    Mat23 J;
    ASSERT_TRUE(cam.Project(p, &px, &J));
    std::function<Vec2(const Eigen::Vector3d&)> f = [&](const Eigen::Vector3d& q) {
      Vec2 out;
      cam.Project(q, &out);
      return out;
    };
    const Mat23 numeric = NumericalJacobian<2, 3>(f, p, 1e-5);
    EXPECT_LT((J - numeric).norm(), 1e-5 * (1.0 + J.norm())) << "p = " << p.transpose();
  }
}

TEST(FisheyeCamera, ProjectionJacobianMatchesNumericalDerivative) {
  ExpectJacobianMatchesNumerical(EndoscopeFisheye(), 70.0 * M_PI / 180.0);
}

TEST(PinholeCamera, ProjectionJacobianMatchesNumericalDerivative) {
  ExpectJacobianMatchesNumerical(DistortedPinhole(), 35.0 * M_PI / 180.0);
}

TEST(CameraModel, PointsBehindOrOutsideAreRejected) {
  const PinholeCamera pin(100, 100, 50, 50, 49.5, 49.5);
  Vec2 px;
  EXPECT_FALSE(pin.Project(Eigen::Vector3d(0, 0, -1), &px));
  const FisheyeCamera fish = EndoscopeFisheye();
  EXPECT_FALSE(fish.Project(Eigen::Vector3d(0, 0, -1), &px));
  EXPECT_GT(fish.max_theta(), 90.0 * M_PI / 180.0);
}

TEST(CameraModel, ResizeAndCropKeepProjectionsConsistent) {
  const FisheyeCamera cam = EndoscopeFisheye();
  const Eigen::Vector3d p(3.0, -2.0, 10.0);
  Vec2 px;
  ASSERT_TRUE(cam.Project(p, &px));
  // Half-size image: a pixel's centre (u + 0.5) scales by 0.5.
  auto half = cam.Resized(320, 240);
  Vec2 px_half;
  ASSERT_TRUE(half->Project(p, &px_half));
  EXPECT_LT((px_half - ((px + Vec2(0.5, 0.5)) * 0.5 - Vec2(0.5, 0.5))).norm(), 1e-9);
  EXPECT_EQ(half->type(), CameraModelType::kFisheye);
  auto crop = cam.Cropped(100, 40, 400, 400);
  Vec2 px_crop;
  ASSERT_TRUE(crop->Project(p, &px_crop));
  EXPECT_LT((px_crop - (px - Vec2(100, 40))).norm(), 1e-12);
  EXPECT_EQ(crop->width(), 400);
}

TEST(CameraModel, InvalidIntrinsicsAreInputErrors) {
  EXPECT_THROW(PinholeCamera(0, 10, 1, 1, 0, 0), InputError);
  EXPECT_THROW(PinholeCamera(10, 10, -1, 1, 0, 0), InputError);
  EXPECT_THROW(FisheyeCamera(10, 10, 1, std::nan(""), 0, 0, Eigen::Vector4d::Zero()), InputError);
}

}  // namespace
}  // namespace perseus

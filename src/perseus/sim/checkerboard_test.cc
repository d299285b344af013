#include "perseus/sim/checkerboard.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "perseus/sim/renderer.h"

namespace perseus::sim {
namespace {

TEST(Checkerboard, DefaultsAreValid) { EXPECT_TRUE(CheckerboardOptions().Check()); }

// OpenCV's detector finds the corners where the camera model projects them. (With a slight
// defocus, as in real calibration images; on perfectly sharp 8-bit edges cornerSubPix itself is
// only good to about 0.04 px.)
TEST(Checkerboard, CornersLandWhereTheCameraModelProjectsThem) {
  const FisheyeCamera cam = MakeEndoscopeCamera(640, 480);
  CheckerboardOptions o;
  o.noise_sigma = 0;
  const Eigen::Matrix3d rot = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
  const Eigen::Vector3d centre(4 * o.square_mm, 2.5 * o.square_mm, 0);
  const SE3 cam_from_board(rot, Eigen::Vector3d(1.5, -1.0, 14.0) - rot * centre);
  const CheckerboardImage img =
      RenderCheckerboard(cam, o, cam_from_board, /*blur_sigma_px=*/1.0, 239, 1);
  cv::Mat grey;
  cv::cvtColor(img.image, grey, cv::COLOR_BGR2GRAY);
  std::vector<cv::Point2f> found;
  const bool ok = cv::findChessboardCorners(grey, cv::Size(o.cols, o.rows), found);
  ASSERT_TRUE(ok);
  cv::cornerSubPix(grey, found, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
  // OpenCV may report the grid in reverse order.
  const Vec2 first(found.front().x, found.front().y);
  const bool reversed =
      (first - img.corners_px.front()).norm() > (first - img.corners_px.back()).norm();
  double worst = 0, sum = 0;
  for (size_t i = 0; i < found.size(); ++i) {
    const Vec2 truth = img.corners_px[reversed ? found.size() - 1 - i : i];
    const double e = (Vec2(found[i].x, found[i].y) - truth).norm();
    worst = std::max(worst, e);
    sum += e;
  }
  EXPECT_LT(sum / found.size(), 0.025);
  EXPECT_LT(worst, 0.05);
}

TEST(Checkerboard, SetHasBlurredAndPartialViews) {
  const FisheyeCamera cam = MakeEndoscopeCamera(160, 120);
  CheckerboardOptions o;
  o.images = 20;
  const auto images = RenderCheckerboards(cam, o, 59.0);
  ASSERT_EQ(images.size(), 20u);
  int blurred = 0, partial = 0;
  for (const auto& im : images) {
    blurred += im.blurred;
    if (im.partial) {
      ++partial;
      EXPECT_LT(std::count(im.corner_visible.begin(), im.corner_visible.end(), true),
                o.cols * o.rows);
    }
  }
  EXPECT_EQ(blurred, 3);
  EXPECT_EQ(partial, 3);
}

}  // namespace
}  // namespace perseus::sim

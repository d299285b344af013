// The calibration test on the simulator's checkerboard images (what `perseus simulate`
// writes into a dataset's calib/): the same images, the same camera model, the same aperture.
// A test-only dependency on perseus::sim (layer 4); the calibration library itself stays in
// camera (layer 2).
#include <cmath>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "perseus/camera/calibration.h"
#include "perseus/sim/checkerboard.h"
#include "perseus/sim/renderer.h"

namespace perseus {
namespace {

struct SimCase {
  int width, height;
  bool under_water = false;  // the board and the endoscope in water: the refracted rays' model
};

class CalibrationOnSimulator : public ::testing::TestWithParam<SimCase> {};

TEST_P(CalibrationOnSimulator, RecoversTheTrueFisheye) {
  const SimCase c = GetParam();
  const FisheyeCamera air = sim::MakeEndoscopeCamera(c.width, c.height);
  const FisheyeCamera truth = c.under_water ? sim::EffectiveSubmergedCamera(air, 1.333) : air;
  if (c.under_water) {
    // The flat port narrows the view: the calibration must find the longer focal length.
    EXPECT_GT(truth.fx(), 1.3 * air.fx());
  }
  // The dataset writer's aperture: half the smaller side minus one pixel, around the principal
  // point (RenderOptions::aperture_radius_px = 0).
  const double aperture = std::min(c.width, c.height) / 2.0 - 1.0;
  sim::CheckerboardOptions board;  // the simulator's defaults: 9x6, 1.5 mm, 20 images
  const std::vector<sim::CheckerboardImage> images =
      sim::RenderCheckerboards(truth, board, aperture);
  ASSERT_EQ(images.size(), 20u);

  CalibrationOptions opt;
  opt.board.cols = board.cols;
  opt.board.rows = board.rows;
  opt.board.square_size = board.square_mm;
  CheckerboardCalibrator calib(opt);
  int partial = 0, blurred = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    calib.AddImage(fmt::format("{:06d}.png", i), images[i].image);
    partial += images[i].partial;
    blurred += images[i].blurred;
  }
  const CalibrationResult r = calib.Calibrate();
  const CameraModel& est = *r.camera;
  std::printf("%dx%d: %d of %zu views used (%d partial, %d blurred rendered), RMS %.4f px\n",
              c.width, c.height, r.num_used, r.views.size(), partial, blurred, r.rms_px);
  std::printf("  fx %.4f (true %.4f, %+.3f%%)  fy %.4f (true %.4f, %+.3f%%)\n", est.fx(),
              truth.fx(), 100 * (est.fx() / truth.fx() - 1), est.fy(), truth.fy(),
              100 * (est.fy() / truth.fy() - 1));
  std::printf("  cx %.4f (true %.4f, %+.3f%%)  cy %.4f (true %.4f, %+.3f%%)\n", est.cx(),
              truth.cx(), 100 * (est.cx() / truth.cx() - 1), est.cy(), truth.cy(),
              100 * (est.cy() / truth.cy() - 1));
  for (const CalibrationView& v : r.views) {
    if (!v.used) std::printf("  dropped %s: %s\n", v.name.c_str(), v.status.c_str());
  }
  // Detected corners agree with the simulator's ground-truth projections.
  for (size_t i = 0; i < images.size(); ++i) {
    if (!r.views[i].used) continue;
    double worst = 0;
    const auto& truth_px = images[i].corners_px;
    const size_t n = truth_px.size();
    for (size_t k = 0; k < n; ++k) {
      const cv::Point2f& d = r.views[i].corners[k];
      const double e1 = std::hypot(d.x - truth_px[k].x(), d.y - truth_px[k].y());
      const double e2 = std::hypot(d.x - truth_px[n - 1 - k].x(), d.y - truth_px[n - 1 - k].y());
      worst = std::max(worst, std::min(e1, e2));
    }
    EXPECT_LT(worst, 0.5) << r.views[i].name;
  }
  EXPECT_LT(r.rms_px, 0.3);
  EXPECT_NEAR(est.fx(), truth.fx(), 0.005 * truth.fx());
  EXPECT_NEAR(est.fy(), truth.fy(), 0.005 * truth.fy());
  EXPECT_NEAR(est.cx(), truth.cx(), 0.005 * truth.cx());
  EXPECT_NEAR(est.cy(), truth.cy(), 0.005 * truth.cy());
  const EndoscopeCircle fov{truth.cx(), truth.cy(), aperture};
  const double diff = MaxProjectionDifference(truth, est, fov, 2);
  std::printf(
      "  max projection difference over the field of view: %.3f px (coverage %.0f%%, "
      "outer ring %.0f%%)\n",
      diff, 100 * r.coverage, 100 * r.edge_coverage);
  EXPECT_LT(diff, 0.3);
}

// The board's pose from its corners through the true fisheye, whichever end the corner list
// starts from: the colouring fixes the order (what hand-eye calibration needs).
TEST(BoardPoseOnSimulator, MatchesTheRenderedPoseInEitherCornerOrder) {
  const FisheyeCamera camera = sim::MakeEndoscopeCamera(640, 480);
  sim::CheckerboardOptions sb;
  sb.images = 4;
  sb.blurred_fraction = 0;
  sb.partial_fraction = 0;
  const auto images = sim::RenderCheckerboards(camera, sb, 239.0);
  CheckerboardOptions board;
  board.cols = sb.cols;
  board.rows = sb.rows;
  board.square_size = sb.square_mm;
  for (const sim::CheckerboardImage& view : images) {
    std::vector<cv::Point2f> corners;
    for (const Vec2& p : view.corners_px) corners.emplace_back(p.x(), p.y());
    const std::vector<cv::Point2f> reversed(corners.rbegin(), corners.rend());
    for (bool reverse : {false, true}) {
      const BoardPose pose =
          EstimateBoardPose(camera, reverse ? reversed : corners, board, view.image);
      EXPECT_EQ(pose.flipped, reverse);
      const SE3 err = view.cam_from_board.Inverse() * pose.cam_from_board;
      EXPECT_LT(err.translation().norm(), 0.01) << "mm";
      EXPECT_LT(Eigen::AngleAxisd(err.rotation_matrix()).angle(), 1e-3) << "rad";
      EXPECT_LT(pose.rms_px, 0.01);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Sizes, CalibrationOnSimulator,
                         ::testing::Values(SimCase{320, 320}, SimCase{640, 480},
                                           SimCase{640, 480, true}),
                         [](const ::testing::TestParamInfo<SimCase>& info) {
                           return fmt::format("{}x{}{}", info.param.width, info.param.height,
                                              info.param.under_water ? "UnderWater" : "");
                         });

}  // namespace
}  // namespace perseus

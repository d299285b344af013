#include "perseus/sim/depth_corruption.h"

#include <cmath>

#include <gtest/gtest.h>

#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus::sim {
namespace {

// A plane at 20 mm with a missing border, as a depth map with an aperture looks.
cv::Mat TestDepth() {
  cv::Mat d(120, 160, CV_32F, cv::Scalar(20.0f));
  d(cv::Rect(0, 0, 160, 10)).setTo(0);
  return d;
}

TEST(DepthCorruption, ScaleAndNoiseAreWhatWasAskedFor) {
  const cv::Mat d = TestDepth();
  Rng rng = testing::TestRng();
  DepthCorruption c;
  c.scale = 1.03;
  c.noise = 0.05;
  const cv::Mat out = CorruptDepth(d, c, rng);
  ASSERT_EQ(out.type(), CV_32F);
  double sum = 0, sum_sq = 0;
  int n = 0;
  for (int v = 0; v < d.rows; ++v)
    for (int u = 0; u < d.cols; ++u) {
      if (d.at<float>(v, u) <= 0) {
        EXPECT_EQ(out.at<float>(v, u), 0.0f) << "a missing pixel stays missing";
        continue;
      }
      const double r = out.at<float>(v, u) / (d.at<float>(v, u) * 1.03) - 1.0;
      sum += r;
      sum_sq += r * r;
      ++n;
    }
  const double mean = sum / n, sd = std::sqrt(sum_sq / n - mean * mean);
  // One frame's smooth field has few degrees of freedom (8×8 values): loose bounds.
  EXPECT_NEAR(mean, 0.0, 0.03);
  EXPECT_GT(sd, 0.02);
  EXPECT_LT(sd, 0.08);
  EXPECT_EQ(cv::countNonZero(out > 0), cv::countNonZero(d > 0)) << "no holes asked for";
}

TEST(DepthCorruption, HolesTakeTheAskedShareOfTheValidPixelsInBlobs) {
  const cv::Mat d = TestDepth();
  const int valid = cv::countNonZero(d > 0);
  for (double holes : {0.1, 0.3, 0.6}) {
    Rng rng = testing::TestRng();
    DepthCorruption c;
    c.holes = holes;
    const cv::Mat out = CorruptDepth(d, c, rng);
    const int kept = cv::countNonZero(out > 0);
    EXPECT_NEAR(1.0 - static_cast<double>(kept) / valid, holes, 0.01) << holes;
    // Where it is not missing the depth is untouched (no noise, no scale).
    EXPECT_EQ(cv::norm(out, d, cv::NORM_INF, out > 0), 0.0);
    // Blobs, not speckle: most missing pixels have all four neighbours missing too (79–99% here;
    // of pixels missing independently at these shares, 0.01–13%).
    int missing = 0, inner = 0;
    for (int v = 11; v < d.rows - 1; ++v)
      for (int u = 1; u < d.cols - 1; ++u) {
        if (out.at<float>(v, u) > 0) continue;
        ++missing;
        inner += out.at<float>(v - 1, u) <= 0 && out.at<float>(v + 1, u) <= 0 &&
                 out.at<float>(v, u - 1) <= 0 && out.at<float>(v, u + 1) <= 0;
      }
    EXPECT_GT(inner, 0.7 * missing) << holes;
  }
}

TEST(DepthCorruption, TheSameSeedGivesTheSameMapAndBadOptionsAreErrors) {
  const cv::Mat d = TestDepth();
  DepthCorruption c;
  c.noise = 0.05;
  c.holes = 0.2;
  Rng a = testing::TestRng(), b = testing::TestRng();
  EXPECT_EQ(cv::norm(CorruptDepth(d, c, a), CorruptDepth(d, c, b), cv::NORM_INF), 0.0);
  c.holes = 1.0;
  Rng r = testing::TestRng();
  EXPECT_THROW(CorruptDepth(d, c, r), Error);
  c.holes = 0.2;
  c.scale = 0;
  EXPECT_THROW(CorruptDepth(d, c, r), Error);
  EXPECT_THROW(CorruptDepth(cv::Mat(4, 4, CV_8U, cv::Scalar(1)), DepthCorruption{}, r), Error);
}

}  // namespace
}  // namespace perseus::sim

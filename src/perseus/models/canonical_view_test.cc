#include "perseus/models/canonical_view.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "perseus/models/depth_estimator.h"
#include "perseus/models/test_util.h"

namespace perseus::models {
namespace {

// A textured plane facing the camera at z = 1, seen by a pinhole camera (fx = fy = f): the
// colour of pixel (x, y) is that of the plane point ((x - cx) / f, (y - cy) / f).
cv::Mat RenderPlane(cv::Size size, double f, double cx, double cy) {
  cv::Mat image(size, CV_8UC3);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const double X = (x - cx) / f, Y = (y - cy) / f;
      const double a = 128 + 90 * std::sin(9 * X) * std::cos(7 * Y);
      const double b = 128 + 90 * std::cos(5 * X + 3 * Y);
      image.at<cv::Vec3b>(y, x) =
          cv::Vec3b(cv::saturate_cast<uchar>(a), cv::saturate_cast<uchar>(b), 100);
    }
  }
  return image;
}

ModelCard CardWithFocal(double focal_px, int input_size) {
  ModelCard card;
  card.input_width = card.input_height = input_size;
  card.focal_px = focal_px;
  return card;
}

// Mean absolute difference of two 8-bit images inside a centred square of half-size r.
double MeanDifference(const cv::Mat& a, const cv::Mat& b, int r) {
  const cv::Rect roi(a.cols / 2 - r, a.rows / 2 - r, 2 * r, 2 * r);
  cv::Mat d;
  cv::absdiff(a(roi), b(roi), d);
  const cv::Scalar m = cv::mean(d);
  return (m[0] + m[1] + m[2]) / 3;
}

TEST(CanonicalView, InactiveWithoutAFocalLengthOrWhenTheyAgree) {
  const cv::Size size(96, 96);
  EXPECT_FALSE(CanonicalView(CardWithFocal(0.0, 32), size, {60, 47.5, 47.5}).active());
  EXPECT_FALSE(CanonicalView(CardWithFocal(20.0, 32), size, {}).active());
  // Training focal 20 px at 32 px input = 60 px at 96: within 2%.
  const CanonicalView close(CardWithFocal(20.0, 32), size, {60.9, 47.5, 47.5});
  EXPECT_FALSE(close.active());
  const cv::Mat image = RenderPlane(size, 60.9, 47.5, 47.5);
  EXPECT_EQ(close.ToCanonical(image).data, image.data);  // untouched
}

// A frame magnified twice against training (e.g. the same endoscope under water): the canonical
// view is what a camera with the training focal length sees, the frame in its middle.
TEST(CanonicalView, AMagnifiedFrameLooksAsWithTheTrainingCamera) {
  const cv::Size size(120, 120);
  const double f0 = 50.0;  // training focal at image size
  const ModelCard card = CardWithFocal(f0 * 40 / 120, 40);
  const ImageIntrinsics camera{2 * f0, 61.0, 58.0};  // off-centre principal point
  const CanonicalView view(card, size, camera);
  ASSERT_TRUE(view.active());
  EXPECT_NEAR(view.zoom(), 0.5, 1e-12);
  const cv::Mat canonical = view.ToCanonical(RenderPlane(size, camera.fx, camera.cx, camera.cy));
  const cv::Mat expected = RenderPlane(size, f0, 59.5, 59.5);
  const double inside = MeanDifference(canonical, expected, 26);  // the frame's part: r < 30
  printf("canonical view of a 2x magnified frame: mean difference %.2f grey levels\n", inside);
  EXPECT_LT(inside, 3.0);
  // Without the view the frame is far from what the model was trained on.
  EXPECT_GT(MeanDifference(RenderPlane(size, camera.fx, camera.cx, camera.cy), expected, 26), 20);
}

TEST(CanonicalView, AWideFrameIsCroppedToTheTrainingFieldOfView) {
  const cv::Size size(120, 120);
  const double f0 = 60.0;
  const ModelCard card = CardWithFocal(f0 / 3, 40);
  const ImageIntrinsics camera{40.0, 59.5, 59.5};
  const CanonicalView view(card, size, camera);
  ASSERT_TRUE(view.active());
  EXPECT_NEAR(view.zoom(), 1.5, 1e-12);
  const cv::Mat canonical = view.ToCanonical(RenderPlane(size, camera.fx, camera.cx, camera.cy));
  EXPECT_LT(MeanDifference(canonical, RenderPlane(size, f0, 59.5, 59.5), 58), 3.0);
}

// Maps come back to the frame's geometry: pixel x of the frame reads the canonical map at
// zoom (x - c) + centre; outside what the canonical view saw they get the fill value.
TEST(CanonicalView, MapsComeBackToTheFramesGeometry) {
  const cv::Size size(100, 100);
  const ImageIntrinsics camera{40.0, 52.0, 47.0};
  const double centre = 49.5;
  for (const double zoom : {0.5, 1.25}) {
    const CanonicalView view(CardWithFocal(zoom * 40.0 / 2, 50), size, camera);
    ASSERT_TRUE(view.active());
    ASSERT_NEAR(view.zoom(), zoom, 1e-12);
    cv::Mat canonical(size, CV_32F);
    for (int v = 0; v < size.height; ++v) {
      for (int u = 0; u < size.width; ++u) canonical.at<float>(v, u) = 3.0f * u + 0.5f * v + 10;
    }
    const cv::Mat back = view.FromCanonical(canonical, -1.0);
    int inside = 0, outside = 0;
    for (int y = 0; y < size.height; ++y) {
      for (int x = 0; x < size.width; ++x) {
        const double u = zoom * (x - camera.cx) + centre, v = zoom * (y - camera.cy) + centre;
        if (u < 0 || v < 0 || u > size.width - 1 || v > size.height - 1) {
          if (u < -1 || v < -1 || u > size.width || v > size.height) {
            EXPECT_EQ(back.at<float>(y, x), -1.0f);
            ++outside;
          }
          continue;
        }
        EXPECT_NEAR(back.at<float>(y, x), 3.0 * u + 0.5 * v + 10, 1e-3) << x << "," << y;
        ++inside;
      }
    }
    EXPECT_GT(inside, 1000);
    if (zoom > 1) {
      EXPECT_GT(outside, 100);
    } else {
      EXPECT_EQ(outside, 0);  // a magnified frame lies wholly inside its canonical view
    }
  }
}

// Through a depth model: with the camera set, its prediction is the model's prediction on the
// frame itself times one factor, the running geometric mean over the frames so far of the median
// ratio of the prediction on the canonical view to it.
TEST(CanonicalView, DepthModelsTakeTheirScaleFromTheCanonicalView) {
  ModelCard card = ReadModelCard(testing::Fixture("tiny_depth.yaml"));
  const cv::Size size(96, 96);
  card.focal_px = 0.5 * 60.0 * card.input_width / size.width;
  const ImageIntrinsics camera{60.0, 47.5, 47.5};
  const CanonicalView view(card, size, camera);
  ASSERT_TRUE(view.active());
  const cv::Mat first = RenderPlane(size, camera.fx, camera.cx, camera.cy);
  // A second frame unlike the first: a brightness ramp.
  cv::Mat second(size, CV_8UC3);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      second.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(2 * x + 20), 60, 200 - y);
    }
  }
  auto plain = CreateDepthEstimator(card);
  // The factor a prediction carries against the plain one (checking that it is one factor).
  auto factor = [&](const DepthPrediction& d, const cv::Mat& image) {
    const DepthPrediction own = plain->Estimate(image);
    std::vector<double> f;
    for (int y = 0; y < size.height; ++y) {
      for (int x = 0; x < size.width; ++x) {
        if (!d.valid.at<uchar>(y, x) || !own.valid.at<uchar>(y, x)) continue;
        f.push_back(d.depth_mm.at<float>(y, x) / own.depth_mm.at<float>(y, x));
      }
    }
    EXPECT_GT(f.size(), 90u * 90u);
    const auto [lo, hi] = std::minmax_element(f.begin(), f.end());
    EXPECT_NEAR(*lo, *hi, 1e-4 * *hi);
    return f.empty() ? 0.0 : f[0];
  };
  // A frame's own ratio: the median over its pixels.
  auto own_ratio = [&](const cv::Mat& image) {
    const DepthPrediction own = plain->Estimate(image);
    const cv::Mat canonical = view.FromCanonical(plain->Estimate(view.ToCanonical(image)).depth_mm);
    std::vector<float> r;
    for (int y = 0; y < size.height; ++y) {
      for (int x = 0; x < size.width; ++x) {
        if (own.valid.at<uchar>(y, x))
          r.push_back(canonical.at<float>(y, x) / own.depth_mm.at<float>(y, x));
      }
    }
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    return static_cast<double>(r[r.size() / 2]);
  };
  auto viewed = CreateDepthEstimator(card);
  viewed->SetCamera(camera);
  const double f1 = factor(viewed->Estimate(first), first);
  const double f2 = factor(viewed->Estimate(second), second);
  const double r1 = own_ratio(first), r2 = own_ratio(second);
  printf("tiny depth model at zoom 0.5: frame ratios %.4f, %.4f; factors %.4f, %.4f\n", r1, r2, f1,
         f2);
  EXPECT_GT(std::abs(r1 - r2), 1e-3);  // the frames disagree, so the mean is seen
  EXPECT_NEAR(f1, r1, 1e-4);
  EXPECT_NEAR(f2, std::sqrt(r1 * r2), 1e-4);
}

}  // namespace
}  // namespace perseus::models

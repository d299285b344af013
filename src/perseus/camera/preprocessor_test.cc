#include "perseus/camera/preprocessor.h"

#include <cmath>

#include <gtest/gtest.h>
#include <Eigen/QR>
#include <opencv2/imgproc.hpp>

#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus {
namespace {

// A wide-angle endoscope: 640×480 sensor, about 130° across the circle.
FisheyeCamera EndoscopeCamera() {
  return FisheyeCamera(640, 480, 205.0, 204.0, 321.3, 238.6,
                       Eigen::Vector4d(0.03, -0.012, 0.004, -0.0008));
}

EndoscopeCircle EndoscopeBorder() { return EndoscopeCircle{321.0, 239.0, 225.0}; }

// Raw image with Gaussian spots (σ in raw px) at the fisheye projections of the points.
cv::Mat RenderSpots(const CameraModel& cam, const std::vector<Eigen::Vector3d>& points,
                    double sigma) {
  cv::Mat img = cv::Mat::zeros(cam.height(), cam.width(), CV_8UC3);
  for (const Eigen::Vector3d& p : points) {
    Vec2 px;
    EXPECT_TRUE(cam.Project(p, &px));
    const int r = static_cast<int>(std::ceil(4 * sigma));
    for (int y = static_cast<int>(px.y()) - r; y <= static_cast<int>(px.y()) + r + 1; ++y) {
      for (int x = static_cast<int>(px.x()) - r; x <= static_cast<int>(px.x()) + r + 1; ++x) {
        if (x < 0 || y < 0 || x >= img.cols || y >= img.rows) continue;
        const double d2 = (Vec2(x, y) - px).squaredNorm();
        const double v = 250.0 * std::exp(-d2 / (2 * sigma * sigma));
        cv::Vec3b& pix = img.at<cv::Vec3b>(y, x);
        for (int c = 0; c < 3; ++c) {
          pix[c] = cv::saturate_cast<uint8_t>(std::max<double>(pix[c], v));
        }
      }
    }
  }
  return img;
}

// Output pixels per raw pixel (largest local magnification) at an output position.
double Magnification(const Preprocessor& pre, const Vec2& out_px) {
  Vec2 a, b, c;
  EXPECT_TRUE(pre.OutputToRaw(out_px, &a) && pre.OutputToRaw(out_px + Vec2(1, 0), &b) &&
              pre.OutputToRaw(out_px + Vec2(0, 1), &c));
  return 1.0 / std::min((b - a).norm(), (c - a).norm());
}

// Sub-pixel peak of the spot near `guess` in an 8-bit BGR image: a quadratic fitted to the log
// intensity around the brightest pixel. The peak of a warped Gaussian spot is where the warp
// maps onto the spot's centre (a centroid would be pulled towards the magnified side).
Vec2 SpotPeak(const cv::Mat& img, const Vec2& guess, int search, int fit) {
  cv::Point best(-1, -1);
  int best_v = -1;
  for (int y = static_cast<int>(std::lround(guess.y())) - search;
       y <= static_cast<int>(std::lround(guess.y())) + search; ++y) {
    for (int x = static_cast<int>(std::lround(guess.x())) - search;
         x <= static_cast<int>(std::lround(guess.x())) + search; ++x) {
      if (x < 0 || y < 0 || x >= img.cols || y >= img.rows) continue;
      if (img.at<cv::Vec3b>(y, x)[1] > best_v) {
        best_v = img.at<cv::Vec3b>(y, x)[1];
        best = cv::Point(x, y);
      }
    }
  }
  Eigen::MatrixXd A(0, 6);
  Eigen::VectorXd b(0);
  for (int dy = -fit; dy <= fit; ++dy) {
    for (int dx = -fit; dx <= fit; ++dx) {
      const double v = img.at<cv::Vec3b>(best.y + dy, best.x + dx)[1];
      if (v < 8) continue;
      A.conservativeResize(A.rows() + 1, 6);
      b.conservativeResize(b.size() + 1);
      A.row(A.rows() - 1) << 1, dx, dy, dx * dx, dx * dy, dy * dy;
      b[b.size() - 1] = std::log(v);
    }
  }
  const Eigen::VectorXd q = A.colPivHouseholderQr().solve(b);
  Eigen::Matrix2d H;
  H << 2 * q[3], q[4], q[4], 2 * q[5];
  const Vec2 off = H.inverse() * -Vec2(q[1], q[2]);
  return Vec2(best.x, best.y) + off;
}

// Fit half-window for a spot of raw σ at an output position.
int FitRadius(const Preprocessor& pre, const Vec2& out_px, double sigma) {
  return sigma * Magnification(pre, out_px) >= 1.5 ? 2 : 1;
}

std::vector<Eigen::Vector3d> PointsInView(const Preprocessor& pre, Rng& rng, int n) {
  // Points whose output pixel is well inside the output image.
  std::vector<Eigen::Vector3d> pts;
  const PinholeCamera& out = pre.output_camera();
  while (static_cast<int>(pts.size()) < n) {
    const Vec2 px(rng.Uniform(12, out.width() - 13), rng.Uniform(12, out.height() - 13));
    // Only where the output sees the aperture, with room for the spot.
    cv::Mat around = pre.valid_mask()(
        cv::Rect(static_cast<int>(px.x()) - 10, static_cast<int>(px.y()) - 10, 21, 21));
    if (cv::countNonZero(around) < 21 * 21) continue;
    Eigen::Vector3d ray;
    EXPECT_TRUE(out.Unproject(px, &ray));
    pts.push_back(ray * rng.Uniform(10.0, 80.0));  // any depth: a ray is a ray
  }
  return pts;
}

TEST(Preprocessor, DefaultOptionsAreValid) {
  EXPECT_TRUE(PreprocessorOptions{}.Check());
  EXPECT_TRUE(CircleDetectionOptions{}.Check());
  PreprocessorOptions bad;
  bad.output_width = 380;
  EXPECT_THROW(bad.Check(), InputError);
  bad = {};
  bad.balance = 1.5;
  EXPECT_THROW(bad.Check(), InputError);
}

// The test: a 3D point projected with the true fisheye, then preprocessed, lands where
// the output pinhole camera projects it.
TEST(Preprocessor, ProjectedPointLandsOnOutputPinholeProjection) {
  const FisheyeCamera cam = EndoscopeCamera();
  Rng rng = testing::TestRng();
  for (double balance : {0.0, 0.5, 1.0}) {
    PreprocessorOptions opt;
    opt.circle = EndoscopeBorder();
    opt.balance = balance;
    const Preprocessor pre(cam, opt);
    const std::vector<Eigen::Vector3d> pts = PointsInView(pre, rng, 12);
    // Spots far enough apart not to overlap: render one at a time.
    double worst = 0;
    for (const Eigen::Vector3d& p : pts) {
      const cv::Mat raw = RenderSpots(cam, {p}, 3.0);
      const Preprocessor::Frame f = pre.Process(raw);
      ASSERT_EQ(f.image.cols, 384);
      ASSERT_EQ(f.image.rows, 384);
      ASSERT_EQ(f.image.type(), CV_8UC3);
      Vec2 expected;
      ASSERT_TRUE(pre.output_camera().Project(p, &expected));
      const Vec2 found = SpotPeak(f.image, expected, 4, FitRadius(pre, expected, 3.0));
      worst = std::max(worst, (found - expected).norm());
    }
    EXPECT_LT(worst, 0.1) << "balance " << balance;
    std::printf("balance %.1f: worst spot error %.4f px\n", balance, worst);
  }
}

// A coordinate image (each raw pixel holds its own position) interpolates linearly and exactly,
// so the output says which raw position each output pixel sampled. The error is returned in pixels
// of the image the remap samples (the raw image after the optional area pre-shrink).
double WorstTableError(const CameraModel& cam, const PreprocessorOptions& opt) {
  const Preprocessor pre(cam, opt);
  cv::Mat coords(cam.height(), cam.width(), CV_32FC2);
  for (int y = 0; y < coords.rows; ++y) {
    for (int x = 0; x < coords.cols; ++x) coords.at<cv::Vec2f>(y, x) = cv::Vec2f(x, y);
  }
  const Preprocessor::Frame f = pre.Process(coords);
  double worst = 0;
  int valid = 0;
  for (int v = 0; v < f.image.rows; v += 3) {
    for (int u = 0; u < f.image.cols; u += 3) {
      if (f.valid_mask.at<uint8_t>(v, u) == 0) continue;
      Eigen::Vector3d ray;
      EXPECT_TRUE(pre.output_camera().Unproject(Vec2(u, v), &ray));
      Vec2 px;
      EXPECT_TRUE(cam.Project(ray, &px));
      const cv::Vec2f got = f.image.at<cv::Vec2f>(v, u);
      worst = std::max(worst, (Vec2(got[0], got[1]) - px).norm());
      ++valid;
    }
  }
  EXPECT_GT(valid, 1000);
  // In units of the (pre-shrunk) image the remap samples.
  return worst / pre.prefilter_factor();
}

TEST(Preprocessor, RemapTableMatchesCameraModelsExactly) {
  PreprocessorOptions opt;
  opt.circle = EndoscopeBorder();
  opt.balance = 0.3;
  // OpenCV's fixed-point remap interpolates in 1/32 px steps.
  EXPECT_LT(WorstTableError(EndoscopeCamera(), opt), 1.0 / 32 + 1e-3);
  Eigen::Matrix<double, 5, 1> d;
  d << -0.28, 0.07, 0.0005, -0.0003, 0.0;
  opt = {};
  opt.output_width = 320;
  opt.output_height = 240;
  EXPECT_LT(WorstTableError(PinholeCamera(640, 480, 420.0, 421.0, 318.0, 242.0, d), opt),
            1.0 / 32 + 1e-3);
}

TEST(Preprocessor, BalanceTradesBlackCornersForFieldOfView) {
  const FisheyeCamera cam = EndoscopeCamera();
  PreprocessorOptions opt;
  opt.circle = EndoscopeBorder();
  opt.balance = 0.0;
  const Preprocessor tight(cam, opt);
  opt.balance = 1.0;
  const Preprocessor full(cam, opt);
  // balance 0: every output pixel is inside the aperture.
  EXPECT_EQ(cv::countNonZero(tight.valid_mask()), 384 * 384);
  // balance 1: black corners, a wider view (shorter focal length) ...
  EXPECT_LT(cv::countNonZero(full.valid_mask()), 384 * 384 * 0.95);
  EXPECT_LT(full.output_camera().fx(), tight.output_camera().fx());
  // ... and every valid raw pixel (up to the 90° limit of a pinhole) is seen.
  const cv::Mat raw_valid = full.RawValidMask();
  int seen = 0, total = 0;
  for (int y = 0; y < raw_valid.rows; y += 4) {
    for (int x = 0; x < raw_valid.cols; x += 4) {
      if (!raw_valid.at<uint8_t>(y, x)) continue;
      ++total;
      Vec2 q;
      if (full.RawToOutput(Vec2(x, y), &q) && q.x() >= -0.5 && q.y() >= -0.5 && q.x() <= 383.5 &&
          q.y() <= 383.5) {
        ++seen;
      }
    }
  }
  EXPECT_GT(seen, 0.98 * total);
  // The output mask agrees with the raw aperture: valid pixels sample inside the circle.
  const EndoscopeCircle c = EndoscopeBorder();
  for (int v = 0; v < 384; v += 5) {
    for (int u = 0; u < 384; u += 5) {
      Vec2 p;
      const bool inside = full.OutputToRaw(Vec2(u, v), &p) &&
                          (p - Vec2(c.cx, c.cy)).norm() <= c.radius * (1 - opt.crop_margin) &&
                          p.x() >= 0 && p.y() >= 0 && p.x() <= 639 && p.y() <= 479;
      EXPECT_EQ(full.valid_mask().at<uint8_t>(v, u) != 0, inside) << u << "," << v;
    }
  }
}

TEST(Preprocessor, ApertureCutByTheSensorEdges) {
  // A circle larger than the sensor is tall (cut at the top and bottom, as on many 4:3
  // endoscope sensors): the valid region is the circle within the image.
  const FisheyeCamera cam = EndoscopeCamera();
  PreprocessorOptions opt;
  opt.circle = EndoscopeCircle{321.0, 239.0, 300.0};
  opt.output_width = 384;
  opt.output_height = 288;
  const Preprocessor tight(cam, opt);
  EXPECT_EQ(cv::countNonZero(tight.valid_mask()), 384 * 288);
  // The default 70° cap keeps the whole output inside this large aperture; a wider cap shows
  // the cut-off corners.
  opt.balance = 1.0;
  EXPECT_EQ(cv::countNonZero(Preprocessor(cam, opt).valid_mask()), 384 * 288);
  opt.max_half_fov_deg = 85.0;
  const Preprocessor full(cam, opt);
  EXPECT_LT(cv::countNonZero(full.valid_mask()), 384 * 288);
  for (int v = 0; v < 288; v += 7) {
    for (int u = 0; u < 384; u += 7) {
      if (!full.valid_mask().at<uint8_t>(v, u)) continue;
      Vec2 p;
      ASSERT_TRUE(full.OutputToRaw(Vec2(u, v), &p));
      EXPECT_TRUE(p.y() >= 0 && p.y() <= 479 && p.x() >= 0 && p.x() <= 639);
      EXPECT_LE((p - Vec2(321, 239)).norm(), 300 * (1 - opt.crop_margin) + 1e-6);
    }
  }
}

TEST(Preprocessor, DepthIsUnchangedAndLabelsAreNearestNeighbour) {
  const FisheyeCamera cam = EndoscopeCamera();
  PreprocessorOptions opt;
  opt.circle = EndoscopeBorder();
  opt.balance = 0.5;
  const Preprocessor pre(cam, opt);
  // z-depth of the tilted plane z = 40 + 0.05 x (mm), rendered in the raw geometry.
  cv::Mat depth(cam.height(), cam.width(), CV_32F);
  cv::Mat labels(cam.height(), cam.width(), CV_8U);
  for (int y = 0; y < depth.rows; ++y) {
    for (int x = 0; x < depth.cols; ++x) {
      Eigen::Vector3d b;
      ASSERT_TRUE(cam.Unproject(Vec2(x, y), &b));
      // Ray t·b meets z = 40 + 0.05 x: t (b.z - 0.05 b.x) = 40.
      const double t = 40.0 / (b.z() - 0.05 * b.x());
      depth.at<float>(y, x) = b.z() > 0.1 ? static_cast<float>(t * b.z()) : 0.f;
      labels.at<uint8_t>(y, x) = static_cast<uint8_t>(1 + (x / 80) + 8 * (y / 120));
    }
  }
  const cv::Mat d_out = pre.ProcessDepth(depth);
  const cv::Mat l_out = pre.ProcessLabels(labels);
  ASSERT_EQ(d_out.type(), CV_32F);
  ASSERT_EQ(l_out.type(), CV_8U);
  int checked = 0;
  for (int v = 0; v < 384; v += 2) {
    for (int u = 0; u < 384; u += 2) {
      const bool valid = pre.valid_mask().at<uint8_t>(v, u) != 0;
      if (!valid) {
        EXPECT_EQ(d_out.at<float>(v, u), 0.f);
        EXPECT_EQ(l_out.at<uint8_t>(v, u), 0);
        continue;
      }
      Vec2 p;
      ASSERT_TRUE(pre.OutputToRaw(Vec2(u, v), &p));
      const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
      // Nearest neighbour: exactly the raw sample (no blending across label edges).
      EXPECT_EQ(l_out.at<uint8_t>(v, u), labels.at<uint8_t>(y, x));
      EXPECT_EQ(d_out.at<float>(v, u), depth.at<float>(y, x));
      // And that z-depth is the output ray's z-depth on the plane (within a raw pixel's step).
      Eigen::Vector3d r;
      ASSERT_TRUE(pre.output_camera().Unproject(Vec2(u, v), &r));
      const double z = 40.0 / (r.z() - 0.05 * r.x()) * r.z();
      EXPECT_NEAR(d_out.at<float>(v, u), z, 0.05);
      ++checked;
    }
  }
  EXPECT_GT(checked, 10000);

  // The inverse mapping brings labels back to the raw geometry.
  const cv::Mat back = pre.UnprocessLabels(l_out);
  ASSERT_EQ(back.size(), labels.size());
  int agree = 0, seen = 0;
  for (int y = 0; y < back.rows; ++y) {
    for (int x = 0; x < back.cols; ++x) {
      if (back.at<uint8_t>(y, x) == 0) continue;
      ++seen;
      agree += back.at<uint8_t>(y, x) == labels.at<uint8_t>(y, x);
    }
  }
  EXPECT_GT(seen, 50000);
  EXPECT_GT(agree, 0.97 * seen);
  const cv::Mat dback = pre.UnprocessDepth(d_out);
  EXPECT_EQ(dback.type(), CV_32F);
  EXPECT_NEAR(dback.at<float>(239, 321), depth.at<float>(239, 321), 0.1);
}

TEST(Preprocessor, LargeRawFramesAreAreaPrefiltered) {
  // A 1920×1440 sensor for a 384² output: shrunk by an integer factor before the remap, and
  // still exact.
  const FisheyeCamera cam(1920, 1440, 615.0, 612.0, 963.9, 715.8,
                          Eigen::Vector4d(0.03, -0.012, 0.004, -0.0008));
  PreprocessorOptions opt;
  opt.circle = EndoscopeCircle{963.0, 717.0, 675.0};
  const Preprocessor pre(cam, opt);
  EXPECT_GE(pre.prefilter_factor(), 2);
  Rng rng = testing::TestRng();
  double worst = 0;
  for (const Eigen::Vector3d& p : PointsInView(pre, rng, 6)) {
    const Preprocessor::Frame f = pre.Process(RenderSpots(cam, {p}, 6.0));
    Vec2 expected;
    ASSERT_TRUE(pre.output_camera().Project(p, &expected));
    worst = std::max(
        worst, (SpotPeak(f.image, expected, 4, FitRadius(pre, expected, 6.0)) - expected).norm());
  }
  EXPECT_LT(worst, 0.1);
  std::printf("worst spot error %.4f px\n", worst);
}

TEST(Preprocessor, DistortedPinholeWithoutCircle) {
  Eigen::Matrix<double, 5, 1> d;
  d << -0.28, 0.07, 0.0005, -0.0003, 0.0;
  const PinholeCamera cam(640, 480, 420.0, 421.0, 318.0, 242.0, d);
  PreprocessorOptions opt;
  opt.output_width = 320;
  opt.output_height = 240;
  const Preprocessor pre(cam, opt);
  EXPECT_EQ(cv::countNonZero(pre.valid_mask()), 320 * 240);
  EXPECT_NEAR(pre.output_camera().fx(), pre.output_camera().fy(), 1e-9);
  Rng rng = testing::TestRng();
  double worst = 0;
  for (const Eigen::Vector3d& p : PointsInView(pre, rng, 8)) {
    const Preprocessor::Frame f = pre.Process(RenderSpots(cam, {p}, 4.0));
    Vec2 expected;
    ASSERT_TRUE(pre.output_camera().Project(p, &expected));
    worst = std::max(
        worst, (SpotPeak(f.image, expected, 4, FitRadius(pre, expected, 4.0)) - expected).norm());
  }
  EXPECT_LT(worst, 0.1);
  std::printf("worst spot error %.4f px\n", worst);
}

TEST(Preprocessor, WrongFrameSizeIsAClearError) {
  const Preprocessor pre(EndoscopeCamera(), PreprocessorOptions{});
  try {
    pre.Process(cv::Mat::zeros(320, 320, CV_8UC3));
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("320x320"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("640x480"), std::string::npos) << e.what();
  }
}

TEST(ParseEndoscopeCircle, AcceptsCentreAndRadius) {
  const EndoscopeCircle c = ParseEndoscopeCircle("320.5, 240,225", "--circle");
  EXPECT_EQ(c.cx, 320.5);
  EXPECT_EQ(c.cy, 240.0);
  EXPECT_EQ(c.radius, 225.0);
  EXPECT_FALSE(ParseEndoscopeCircle("none", "--circle").valid());
  EXPECT_THROW(ParseEndoscopeCircle("320,240", "--circle"), InputError);
  EXPECT_THROW(ParseEndoscopeCircle("320,240,-1", "--circle"), InputError);
}

TEST(DetectEndoscopeCircle, FindsTheApertureAndNothingWithoutOne) {
  Rng rng = testing::TestRng();
  const Vec2 c(322.3, 238.7);
  const double r = 221.4;
  cv::Mat img(480, 640, CV_8UC3);
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const double d = (Vec2(x, y) - c).norm();
      // Lit interior with vignetting and texture, a dark lumen off-centre; black outside.
      double v = d <= r ? 60 + 120 * (1 - 0.6 * (d / r) * (d / r)) + 20 * std::sin(x * 0.3) : 3;
      if ((Vec2(x, y) - Vec2(360, 220)).norm() < 60) v = 25;
      v += rng.Normal(0, 2);
      img.at<cv::Vec3b>(y, x) = cv::Vec3b::all(cv::saturate_cast<uint8_t>(v));
    }
  }
  const EndoscopeCircle found = DetectEndoscopeCircle(img);
  ASSERT_TRUE(found.valid());
  EXPECT_NEAR(found.cx, c.x(), 1.0);
  EXPECT_NEAR(found.cy, c.y(), 1.0);
  EXPECT_NEAR(found.radius, r, 1.5);

  // A circle cut by the top and bottom of the sensor is still found from its sides.
  const Vec2 c2(320, 240);
  const double r2 = 290;
  cv::Mat cut(480, 640, CV_8U);
  for (int y = 0; y < cut.rows; ++y) {
    for (int x = 0; x < cut.cols; ++x)
      cut.at<uint8_t>(y, x) = (Vec2(x, y) - c2).norm() <= r2 ? 150 : 0;
  }
  const EndoscopeCircle found2 = DetectEndoscopeCircle(cut);
  ASSERT_TRUE(found2.valid());
  EXPECT_NEAR(found2.radius, r2, 1.5);

  // A full frame without a border.
  const cv::Mat lit(480, 640, CV_8UC3, cv::Scalar(120, 110, 100));
  EXPECT_FALSE(DetectEndoscopeCircle(lit).valid());
}

}  // namespace
}  // namespace perseus

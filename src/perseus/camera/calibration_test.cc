#include "perseus/camera/calibration.h"

#include <cmath>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "perseus/camera/calibration_io.h"
#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus {
namespace {

// ------------------------------------------------------------------ synthetic endoscope boards
// Renders a checkerboard plane through a known camera: every sub-pixel ray is unprojected with
// the true model and intersected with the board plane (supersampled), then blur, vignetting,
// noise and the black circular border of an endoscope are applied.

struct BoardRenderOptions {
  int supersample = 3;
  double blur_sigma = 0.7;   // px
  double noise_sigma = 2.0;  // grey levels
  double vignetting = 0.6;   // brightness lost at the rim
  EndoscopeCircle circle;
};

class BoardRenderer {
 public:
  BoardRenderer(const CameraModel& cam, const CheckerboardOptions& board,
                const BoardRenderOptions& opt)
      : cam_(cam.Clone()), board_(board), opt_(opt) {
    const int s = opt.supersample;
    rays_.resize(static_cast<size_t>(cam.width()) * cam.height() * s * s);
    valid_.resize(rays_.size());
    size_t k = 0;
    for (int y = 0; y < cam.height(); ++y) {
      for (int x = 0; x < cam.width(); ++x) {
        for (int sy = 0; sy < s; ++sy) {
          for (int sx = 0; sx < s; ++sx, ++k) {
            const Vec2 px(x - 0.5 + (sx + 0.5) / s, y - 0.5 + (sy + 0.5) / s);
            Eigen::Vector3d ray;
            valid_[k] = cam.Unproject(px, &ray);
            rays_[k] = ray;
          }
        }
      }
    }
  }

  // The board pose cam_from_board = (R, t); t in mm.
  cv::Mat Render(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, Rng& rng,
                 double blur_sigma) const {
    const int s = opt_.supersample;
    const double sq = board_.square_size;
    const Eigen::Vector3d n = R.col(2);
    cv::Mat img(cam_->height(), cam_->width(), CV_32F);
    size_t k = 0;
    for (int y = 0; y < img.rows; ++y) {
      for (int x = 0; x < img.cols; ++x) {
        double sum = 0;
        for (int i = 0; i < s * s; ++i, ++k) {
          double v = 70.0;  // background
          const double denom = n.dot(rays_[k]);
          if (valid_[k] && std::abs(denom) > 1e-9) {
            const double lambda = n.dot(t) / denom;
            if (lambda > 0) {
              const Eigen::Vector3d b = R.transpose() * (lambda * rays_[k] - t);
              const double bx = b.x() / sq, by = b.y() / sq;
              // Squares from -1 to cols (inner corners at 0..cols-1), a one-square white margin.
              if (bx >= -2 && bx <= board_.cols + 1 && by >= -2 && by <= board_.rows + 1) {
                v = 215.0;
                if (bx >= -1 && bx < board_.cols && by >= -1 && by < board_.rows) {
                  const int parity =
                      (static_cast<int>(std::floor(bx)) + static_cast<int>(std::floor(by))) & 1;
                  v = parity ? 215.0 : 25.0;
                }
              }
            }
          }
          sum += v;
        }
        img.at<float>(y, x) = static_cast<float>(sum / (s * s));
      }
    }
    if (blur_sigma > 0) cv::GaussianBlur(img, img, cv::Size(0, 0), blur_sigma);
    cv::Mat out(img.size(), CV_8UC3);
    const EndoscopeCircle& c = opt_.circle;
    for (int y = 0; y < img.rows; ++y) {
      for (int x = 0; x < img.cols; ++x) {
        double v = img.at<float>(y, x);
        double r = 0.0;
        if (c.valid()) r = std::hypot(x - c.cx, y - c.cy) / c.radius;
        v *= 1.0 - opt_.vignetting * std::min(1.0, r * r);
        // The aperture's rim: a soft edge over about one pixel.
        if (c.valid()) v *= std::clamp((c.radius - std::hypot(x - c.cx, y - c.cy)) + 0.5, 0.0, 1.0);
        v += rng.Normal(0.0, opt_.noise_sigma);
        // A warm cast, as in endoscopy.
        out.at<cv::Vec3b>(y, x) =
            cv::Vec3b(cv::saturate_cast<uint8_t>(0.8 * v), cv::saturate_cast<uint8_t>(0.9 * v),
                      cv::saturate_cast<uint8_t>(v));
      }
    }
    return out;
  }

  // Corner projections with the true camera (false if any is outside the circle or image).
  bool Corners(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double margin_px,
               std::vector<cv::Point2f>* out = nullptr) const {
    for (int j = 0; j < board_.rows; ++j) {
      for (int i = 0; i < board_.cols; ++i) {
        const Eigen::Vector3d p = R * Eigen::Vector3d(i, j, 0) * board_.square_size + t;
        Vec2 px;
        if (!cam_->Project(p, &px)) return false;
        if (px.x() < margin_px || px.y() < margin_px || px.x() > cam_->width() - 1 - margin_px ||
            px.y() > cam_->height() - 1 - margin_px) {
          return false;
        }
        if (opt_.circle.valid() && std::hypot(px.x() - opt_.circle.cx, px.y() - opt_.circle.cy) >
                                       opt_.circle.radius - margin_px) {
          return false;
        }
        if (out) out->emplace_back(px.x(), px.y());
      }
    }
    return true;
  }

 private:
  std::unique_ptr<CameraModel> cam_;
  CheckerboardOptions board_;
  BoardRenderOptions opt_;
  std::vector<Eigen::Vector3d> rays_;
  std::vector<bool> valid_;
};

// A random board pose whose centre is seen at angle theta_c (rad) from the axis, at `dist` mm,
// tilted by up to max_tilt (rad), facing the camera.
void RandomPose(const CheckerboardOptions& board, Rng& rng, double theta_c, double dist,
                double max_tilt, Eigen::Matrix3d* R, Eigen::Vector3d* t) {
  const double phi = rng.Uniform(0, 2 * M_PI);
  const Eigen::Vector3d dir(std::sin(theta_c) * std::cos(phi), std::sin(theta_c) * std::sin(phi),
                            std::cos(theta_c));
  // Board z along the viewing direction, then tilt and roll.
  const Eigen::Quaterniond look = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), dir);
  const double tilt_axis = rng.Uniform(0, 2 * M_PI);
  const Eigen::AngleAxisd tilt(rng.Uniform(0.3, 1.0) * max_tilt,
                               Eigen::Vector3d(std::cos(tilt_axis), std::sin(tilt_axis), 0));
  const Eigen::AngleAxisd roll(rng.Uniform(-0.5, 0.5), Eigen::Vector3d::UnitZ());
  *R = (look * tilt * roll).toRotationMatrix();
  const Eigen::Vector3d centre_board((board.cols - 1) * board.square_size / 2,
                                     (board.rows - 1) * board.square_size / 2, 0);
  *t = dist * dir - *R * centre_board;
}

// The typical endoscope: 320×320, about 150° across the circle.
FisheyeCamera TrueCamera() {
  return FisheyeCamera(320, 320, 101.3, 100.8, 160.7, 158.9,
                       Eigen::Vector4d(0.021, -0.0105, 0.0042, -0.0009));
}
EndoscopeCircle TrueCircle() { return EndoscopeCircle{160.2, 159.4, 152.0}; }

struct Scene {
  std::vector<cv::Mat> images;
  std::vector<std::string> names;
  std::vector<std::string> kind;  // "good", "blurred", "partial", "empty"
};

Scene MakeScene(const CameraModel& cam, const CheckerboardOptions& board, Rng& rng, int num_good) {
  BoardRenderOptions ro;
  ro.circle = TrueCircle();
  const BoardRenderer renderer(cam, board, ro);
  Scene scene;
  auto add = [&](const cv::Mat& img, const std::string& kind) {
    scene.names.push_back(fmt::format("{:02d}_{}.png", scene.images.size(), kind));
    scene.images.push_back(img);
    scene.kind.push_back(kind);
  };
  // Views spread over the field of view, from the centre to the rim.
  int made = 0;
  for (int attempt = 0; made < num_good && attempt < 5000; ++attempt) {
    const bool central = made % 4 == 0;
    const double theta_c = central ? rng.Uniform(0, 0.3) : rng.Uniform(0.6, 1.3);
    const double dist = rng.Uniform(13, 22);
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    RandomPose(board, rng, theta_c, dist, central ? 0.9 : 0.7, &R, &t);
    if (!renderer.Corners(R, t, 4.0)) continue;
    add(renderer.Render(R, t, rng, made % 7 == 3 ? 1.6 : ro.blur_sigma),
        made % 7 == 3 ? "blurred" : "good");
    ++made;
  }
  EXPECT_EQ(made, num_good);
  // Partial boards: part of the board beyond the aperture.
  for (int made_partial = 0, attempt = 0; made_partial < 2 && attempt < 5000; ++attempt) {
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    RandomPose(board, rng, rng.Uniform(1.1, 1.3), 16, 0.4, &R, &t);
    if (renderer.Corners(R, t, -30.0) && !renderer.Corners(R, t, 0.0)) {
      add(renderer.Render(R, t, rng, ro.blur_sigma), "partial");
      ++made_partial;
    }
  }
  // No board at all: the board far behind the camera's view (only background), and a very
  // blurred one.
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  add(renderer.Render(R, Eigen::Vector3d(0, 0, -50), rng, ro.blur_sigma), "empty");
  Eigen::Vector3d t;
  RandomPose(board, rng, 0.2, 18, 0.3, &R, &t);
  add(renderer.Render(R, t, rng, 6.0), "empty");
  return scene;
}

TEST(Calibration, DefaultOptionsAreValid) {
  EXPECT_TRUE(CheckerboardOptions{}.Check());
  EXPECT_TRUE(CalibrationOptions{}.Check());
  CheckerboardOptions b;
  ParseBoardSize("9x6", &b);
  EXPECT_EQ(b.cols, 9);
  EXPECT_EQ(b.rows, 6);
  ParseBoardSize(" 7X5 ", &b);
  EXPECT_EQ(b.cols, 7);
  EXPECT_THROW(ParseBoardSize("9*6", &b), InputError);
  EXPECT_THROW(ParseBoardSize("2x6", &b), InputError);
}

TEST(Calibration, RenderedCornersAreWhereTheCameraProjectsThem) {
  // Checks the test renderer itself: detected corners of a sharp, centred view sit on the true
  // projections.
  const FisheyeCamera cam = TrueCamera();
  CheckerboardOptions board;
  BoardRenderOptions ro;
  ro.circle = TrueCircle();
  ro.noise_sigma = 0.5;
  const BoardRenderer renderer(cam, board, ro);
  Rng rng = testing::TestRng();
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  do {
    RandomPose(board, rng, 0.1, 18, 0.3, &R, &t);
  } while (!renderer.Corners(R, t, 10));
  std::vector<cv::Point2f> truth;
  renderer.Corners(R, t, 10, &truth);
  const BoardDetection det = DetectCheckerboard(renderer.Render(R, t, rng, 0.7), board);
  ASSERT_TRUE(det.found) << det.reason;
  double worst = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    // The detector may order the symmetric board either way round.
    worst = std::max(worst, static_cast<double>(
                                std::min(cv::norm(det.corners[i] - truth[i]),
                                         cv::norm(det.corners[i] - truth[truth.size() - 1 - i]))));
  }
  EXPECT_LT(worst, 0.15);
}

// The robustness test: blur, partial boards and images without a board; calibration
// succeeds, recovers the camera, and says which images it dropped and why.
TEST(Calibration, FisheyeFromEndoscopeImagesWithBadViews) {
  const FisheyeCamera truth = TrueCamera();
  CalibrationOptions opt;
  opt.board.cols = 9;
  opt.board.rows = 6;
  opt.board.square_size = 1.5;
  Rng rng = testing::TestRng();
  const Scene scene = MakeScene(truth, opt.board, rng, 22);
  CheckerboardCalibrator calib(opt);
  for (size_t i = 0; i < scene.images.size(); ++i) calib.AddImage(scene.names[i], scene.images[i]);
  const CalibrationResult r = calib.Calibrate();
  ASSERT_TRUE(r.camera);
  EXPECT_EQ(r.camera->type(), CameraModelType::kFisheye);
  std::printf("RMS %.3f px, %d of %zu views used, coverage %.0f%%, edge %.0f%%\n", r.rms_px,
              r.num_used, r.views.size(), 100 * r.coverage, 100 * r.edge_coverage);
  std::printf("fx %.3f (%.3f)  fy %.3f (%.3f)  cx %.3f (%.3f)  cy %.3f (%.3f)\n", r.camera->fx(),
              truth.fx(), r.camera->fy(), truth.fy(), r.camera->cx(), truth.cx(), r.camera->cy(),
              truth.cy());
  for (const CalibrationView& v : r.views) {
    std::printf("  %-16s %-8s %s%s\n", v.name.c_str(), v.method.c_str(), v.status.c_str(),
                v.rms_px >= 0 ? fmt::format(" (RMS {:.3f})", v.rms_px).c_str() : "");
  }
  EXPECT_LT(r.rms_px, 0.3);
  EXPECT_NEAR(r.camera->fx(), truth.fx(), 0.005 * truth.fx());
  EXPECT_NEAR(r.camera->fy(), truth.fy(), 0.005 * truth.fy());
  EXPECT_NEAR(r.camera->cx(), truth.cx(), 0.005 * truth.cx());
  EXPECT_NEAR(r.camera->cy(), truth.cy(), 0.005 * truth.cy());
  const double diff = MaxProjectionDifference(truth, *r.camera, TrueCircle(), 2);
  std::printf("max projection difference over the field of view: %.3f px\n", diff);
  EXPECT_LT(diff, 0.3);
  // Every image without a board is dropped with a reason; the circle was found for coverage.
  for (size_t i = 0; i < r.views.size(); ++i) {
    if (scene.kind[i] == "empty" || scene.kind[i] == "partial") {
      EXPECT_FALSE(r.views[i].used) << r.views[i].name;
      EXPECT_NE(r.views[i].status.find("no 9x6 checkerboard found"), std::string::npos)
          << r.views[i].name << ": " << r.views[i].status;
    }
    if (!r.views[i].used) {
      EXPECT_FALSE(r.views[i].status.empty());
    }
  }
  EXPECT_GE(r.num_used, 15);
  EXPECT_TRUE(r.circle.valid());
  EXPECT_NEAR(r.circle.radius, TrueCircle().radius, 2.0);
  // The report picture.
  const cv::Mat pic = calib.DrawReport(r);
  EXPECT_GE(pic.cols, 640);
  EXPECT_EQ(pic.type(), CV_8UC3);
  cv::imwrite(testing::TempDir() + "/coverage.png", pic);
}

TEST(Calibration, PinholeModelOnAMildLens) {
  Eigen::Matrix<double, 5, 1> d;
  d << -0.21, 0.05, 0.0004, -0.0006, 0.0;
  const PinholeCamera truth(320, 320, 240.0, 239.0, 161.0, 158.5, d);
  CalibrationOptions opt;
  opt.model = CameraModelType::kPinhole;
  opt.board.square_size = 1.0;
  BoardRenderOptions ro;
  const BoardRenderer renderer(truth, opt.board, ro);
  Rng rng = testing::TestRng();
  CheckerboardCalibrator calib(opt);
  for (int made = 0, attempt = 0; made < 20 && attempt < 5000; ++attempt) {
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    RandomPose(opt.board, rng, rng.Uniform(0, 0.35), rng.Uniform(14, 20), 0.6, &R, &t);
    if (!renderer.Corners(R, t, 6.0)) continue;
    calib.AddImage(fmt::format("{}.png", made++), renderer.Render(R, t, rng, 0.7));
  }
  const CalibrationResult r = calib.Calibrate();
  EXPECT_EQ(r.camera->type(), CameraModelType::kPinhole);
  EXPECT_LT(r.rms_px, 0.3);
  EXPECT_NEAR(r.camera->fx(), truth.fx(), 0.005 * truth.fx());
  EXPECT_NEAR(r.camera->cx(), truth.cx(), 0.005 * truth.cx());
  // The pinhole polynomial only holds where the boards were; compare the central region.
  EXPECT_LT(MaxProjectionDifference(truth, *r.camera, EndoscopeCircle{160, 160, 110}, 4), 0.3);
}

TEST(Calibration, CornersAddedDirectlyAndOutliersAreDropped) {
  // Exact corners from the true camera, one view corrupted: the corrupted view is reported as an
  // outlier and the rest recover the camera almost exactly.
  const FisheyeCamera truth = TrueCamera();
  CalibrationOptions opt;
  opt.board.square_size = 1.5;
  BoardRenderOptions ro;
  ro.circle = TrueCircle();
  ro.supersample = 1;
  const BoardRenderer renderer(truth, opt.board, ro);
  Rng rng = testing::TestRng();
  CheckerboardCalibrator calib(opt);
  int made = 0;
  for (int attempt = 0; made < 24 && attempt < 5000; ++attempt) {
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    RandomPose(opt.board, rng, made % 3 == 0 ? 0.1 : rng.Uniform(0.6, 1.3), 16, 0.8, &R, &t);
    std::vector<cv::Point2f> c;
    if (!renderer.Corners(R, t, 2.0, &c)) continue;
    for (cv::Point2f& p : c) p += cv::Point2f(rng.Normal(0, 0.05), rng.Normal(0, 0.05));
    if (made == 5) {
      for (cv::Point2f& p : c) p += cv::Point2f(rng.Normal(0, 3.0), rng.Normal(0, 3.0));
    }
    calib.AddCorners(fmt::format("view{}", made++), cv::Size(320, 320), c);
  }
  // A repeat of view 0 is a near-duplicate.
  calib.AddCorners("again", cv::Size(320, 320), calib.views()[0].corners);
  EXPECT_EQ(calib.views().back().status, "near-duplicate of view0");
  const CalibrationResult r = calib.Calibrate();
  EXPECT_FALSE(r.views[5].used);
  EXPECT_NE(r.views[5].status.find("outlier"), std::string::npos) << r.views[5].status;
  EXPECT_EQ(r.num_used, 23);
  EXPECT_LT(r.rms_px, 0.1);
  EXPECT_LT(MaxProjectionDifference(truth, *r.camera, TrueCircle(), 4), 0.3);
}

TEST(Calibration, ClearErrors) {
  CalibrationOptions opt;
  CheckerboardCalibrator calib(opt);
  // Never a board: one clear error naming the board and the count.
  const cv::Mat blank(240, 320, CV_8UC3, cv::Scalar(90, 90, 90));
  for (int i = 0; i < 3; ++i) calib.AddImage(fmt::format("img{}.png", i), blank);
  try {
    calib.Calibrate();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("board was found in 0 of 3 images and 0 views are usable"),
              std::string::npos)
        << e.what();
  }
  // An unchanged image (a still video) is skipped before detection.
  EXPECT_EQ(calib.views()[1].status, "near-duplicate of img0.png (image unchanged)");
  // Images of different sizes.
  try {
    calib.AddImage("big.png", cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(0)));
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("big.png: image is 640x480 but the previous images are "
                                         "320x240"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace perseus

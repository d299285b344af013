#include "perseus/sim/checkerboard.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "perseus/util/check.h"
#include "perseus/util/random.h"

namespace perseus::sim {
namespace {

constexpr float kWhite = 0.85f, kBlack = 0.06f, kBackground = 0.03f;

}  // namespace

bool CheckerboardOptions::Check() const {
  PERSEUS_CHECK(cols >= 2 && rows >= 2, "checkerboard: needs at least 2x2 inner corners");
  PERSEUS_CHECK(square_mm > 0, "checkerboard: square_mm must be > 0, found {}", square_mm);
  PERSEUS_CHECK(images >= 0, "checkerboard: images must be >= 0");
  PERSEUS_CHECK(supersample >= 1 && supersample <= 16, "checkerboard: supersample in [1, 16]");
  return true;
}

std::vector<Eigen::Vector3d> BoardCorners(const CheckerboardOptions& o) {
  std::vector<Eigen::Vector3d> c;
  for (int j = 0; j < o.rows; ++j) {
    for (int i = 0; i < o.cols; ++i) c.emplace_back(i * o.square_mm, j * o.square_mm, 0.0);
  }
  return c;
}

CheckerboardImage RenderCheckerboard(const CameraModel& camera, const CheckerboardOptions& o,
                                     const SE3& cam_from_board, double blur_sigma_px,
                                     double aperture_radius_px, uint64_t noise_seed) {
  const int w = camera.width(), h = camera.height();
  const SE3 board_from_cam = cam_from_board.Inverse();
  const Eigen::Matrix3d R = board_from_cam.rotation_matrix();
  const Eigen::Vector3d origin = board_from_cam.translation();
  const double sq = o.square_mm;
  // Region code and intensity of a point of the board plane.
  auto region = [&](const Vec2& px, float* value) -> int {
    Eigen::Vector3d b;
    if (!camera.Unproject(px, &b)) {
      *value = kBackground;
      return -3;
    }
    const Eigen::Vector3d d = R * b;
    if (std::abs(d.z()) < 1e-12) {
      *value = kBackground;
      return -2;
    }
    const double t = -origin.z() / d.z();
    if (t <= 0) {
      *value = kBackground;
      return -2;
    }
    const double u = (origin.x() + t * d.x()) / sq, v = (origin.y() + t * d.y()) / sq;
    // Squares from -1 to cols-1 (cols + 1 of them), a one-square white margin around.
    if (u < -2 || v < -2 || u >= o.cols + 1 || v >= o.rows + 1) {
      *value = kBackground;
      return -2;
    }
    const int i = static_cast<int>(std::floor(u)), j = static_cast<int>(std::floor(v));
    if (i < -1 || j < -1 || i >= o.cols || j >= o.rows) {
      *value = kWhite;
      return -1;
    }
    const bool black = ((i + j) & 1) == 0;
    *value = black ? kBlack : kWhite;
    return (j + 2) * (o.cols + 4) + (i + 2);
  };
  // Intensity at the pixel corners first; a pixel whose four corners share a region is uniform,
  // the others are supersampled.
  std::vector<float> corner_val(static_cast<size_t>(w + 1) * (h + 1));
  std::vector<int> corner_reg(corner_val.size());
  tbb::parallel_for(tbb::blocked_range<int>(0, h + 1, 4), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) {
      for (int x = 0; x <= w; ++x) {
        const size_t k = static_cast<size_t>(y) * (w + 1) + x;
        corner_reg[k] = region(Vec2(x - 0.5, y - 0.5), &corner_val[k]);
      }
    }
  });
  cv::Mat img(h, w, CV_32F);
  const int ss = o.supersample;
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 4), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) {
      float* row = img.ptr<float>(y);
      for (int x = 0; x < w; ++x) {
        const size_t k = static_cast<size_t>(y) * (w + 1) + x;
        const int r0 = corner_reg[k];
        if (r0 == corner_reg[k + 1] && r0 == corner_reg[k + w + 1] && r0 == corner_reg[k + w + 2]) {
          float v;
          region(Vec2(x, y), &v);
          row[x] = v;
          continue;
        }
        double sum = 0;
        for (int a = 0; a < ss; ++a) {
          for (int b = 0; b < ss; ++b) {
            float v;
            region(Vec2(x - 0.5 + (b + 0.5) / ss, y - 0.5 + (a + 0.5) / ss), &v);
            sum += v;
          }
        }
        row[x] = static_cast<float>(sum / (ss * ss));
      }
    }
  });
  if (blur_sigma_px > 0) cv::GaussianBlur(img, img, cv::Size(0, 0), blur_sigma_px);
  cv::Mat noise(h, w, CV_32F);
  cv::RNG rng(MixSeed(noise_seed, 0xB0A2D));
  rng.fill(noise, cv::RNG::NORMAL, 0.0, o.noise_sigma);
  img += noise;
  // Smooth illumination fall-off and the black aperture.
  for (int y = 0; y < h; ++y) {
    float* row = img.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      const double rr = std::hypot(x - camera.cx(), y - camera.cy()) / aperture_radius_px;
      const double vig =
          (1.0 - 0.35 * rr * rr) * std::clamp(aperture_radius_px * (1 - rr) + 0.5, 0.0, 1.0);
      row[x] = static_cast<float>(std::clamp(row[x] * vig, 0.0, 1.0));
    }
  }
  cv::Mat img8, bgr;
  img.convertTo(img8, CV_8U, 255.0);
  cv::cvtColor(img8, bgr, cv::COLOR_GRAY2BGR);
  CheckerboardImage out;
  out.image = bgr;
  out.cam_from_board = cam_from_board;
  for (const Eigen::Vector3d& c : BoardCorners(o)) {
    Vec2 px(-1, -1);
    const bool ok = camera.Project(cam_from_board * c, &px);
    out.corners_px.push_back(px);
    out.corner_visible.push_back(
        ok && std::hypot(px.x() - camera.cx(), px.y() - camera.cy()) < aperture_radius_px - 3 &&
        px.x() >= 0 && px.y() >= 0 && px.x() <= w - 1 && px.y() <= h - 1);
  }
  return out;
}

std::vector<CheckerboardImage> RenderCheckerboards(const CameraModel& camera,
                                                   const CheckerboardOptions& o,
                                                   double aperture_radius_px) {
  o.Check();
  Rng rng(MixSeed(o.seed, 0xCA11B));
  std::vector<CheckerboardImage> images;
  const Eigen::Vector3d centre((o.cols - 1) * o.square_mm / 2, (o.rows - 1) * o.square_mm / 2, 0);
  const int n_blur = static_cast<int>(std::round(o.blurred_fraction * o.images));
  const int n_partial = static_cast<int>(std::round(o.partial_fraction * o.images));
  for (int k = 0; k < o.images; ++k) {
    const bool partial = k >= o.images - n_partial;
    const bool blurred = !partial && k >= o.images - n_partial - n_blur;
    const double dist = rng.Uniform(12.0, 25.0) * o.square_mm / 1.5;
    // Direction of the board centre from the camera: within 30° of the axis (50–58° partial).
    const double off = (partial ? rng.Uniform(50.0, 58.0) : rng.Uniform(0.0, 30.0)) * M_PI / 180;
    const double az = rng.Uniform(-M_PI, M_PI);
    const Eigen::Vector3d dir(std::sin(off) * std::cos(az), std::sin(off) * std::sin(az),
                              std::cos(off));
    const Eigen::Matrix3d rot =
        (Eigen::AngleAxisd(rng.Uniform(-0.5, 0.5), Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(rng.Uniform(-0.6, 0.6), Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(rng.Uniform(-0.6, 0.6), Eigen::Vector3d::UnitY()))
            .toRotationMatrix();
    const Eigen::Vector3d t = dist * dir - rot * centre;
    CheckerboardImage img =
        RenderCheckerboard(camera, o, SE3(Mat3(rot), t), blurred ? o.blur_sigma_px : 0.0,
                           aperture_radius_px, MixSeed(o.seed, k));
    img.blurred = blurred;
    img.partial = partial;
    images.push_back(std::move(img));
  }
  return images;
}

}  // namespace perseus::sim

#include "perseus/camera/preprocessor.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <regex>

#include <Eigen/QR>
#include <opencv2/imgproc.hpp>

#include "perseus/util/check.h"

namespace perseus {
namespace {

// Output coordinate given to invalid pixels: far enough outside any image that the remap's
// constant border (0) fills them, also under bilinear interpolation.
constexpr float kOutside = -16.0f;

bool FitCircle(const std::vector<Vec2>& pts, const std::vector<int>& idx, Vec2* c, double* r) {
  // Algebraic (Kasa) fit: x² + y² + D x + E y + F = 0, least squares.
  if (idx.size() < 3) return false;
  Eigen::MatrixXd A(idx.size(), 3);
  Eigen::VectorXd b(idx.size());
  for (size_t i = 0; i < idx.size(); ++i) {
    const Vec2& p = pts[idx[i]];
    A(i, 0) = p.x();
    A(i, 1) = p.y();
    A(i, 2) = 1.0;
    b[i] = -(p.x() * p.x() + p.y() * p.y());
  }
  const Eigen::Vector3d s = A.colPivHouseholderQr().solve(b);
  if (!s.allFinite()) return false;
  *c = Vec2(-s[0] / 2, -s[1] / 2);
  const double r2 = c->squaredNorm() - s[2];
  if (!(r2 > 0)) return false;
  *r = std::sqrt(r2);
  return true;
}

}  // namespace

EndoscopeCircle ParseEndoscopeCircle(const std::string& text, const std::string& what) {
  if (text == "none") return {};
  static const std::regex re("^\\s*([-+0-9.eE]+)\\s*,\\s*([-+0-9.eE]+)\\s*,\\s*([-+0-9.eE]+)\\s*$");
  std::smatch m;
  PERSEUS_CHECK(std::regex_match(text, m, re), "{}: expected none or CX,CY,R (px), found '{}'",
                what, text);
  EndoscopeCircle c{std::stod(m[1]), std::stod(m[2]), std::stod(m[3])};
  PERSEUS_CHECK(c.radius > 0 && std::isfinite(c.cx) && std::isfinite(c.cy),
                "{}: expected a positive radius and a finite centre, found '{}'", what, text);
  return c;
}

bool CircleDetectionOptions::Check() const {
  PERSEUS_CHECK(threshold > 0 && threshold < 255, "circle detection: threshold in (0, 255)");
  PERSEUS_CHECK_GE(num_rays, 16, "circle detection: num_rays");
  PERSEUS_CHECK(min_ray_fraction > 0 && min_ray_fraction <= 1,
                "circle detection: min_ray_fraction in (0, 1], found {}", min_ray_fraction);
  PERSEUS_CHECK_GT(inlier_px, 0.0, "circle detection: inlier_px");
  return true;
}

EndoscopeCircle DetectEndoscopeCircle(const cv::Mat& image, const CircleDetectionOptions& o) {
  o.Check();
  PERSEUS_CHECK(!image.empty() && image.depth() == CV_8U,
                "DetectEndoscopeCircle: expected a non-empty 8-bit image");
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = image;
  }
  cv::GaussianBlur(grey, grey, cv::Size(5, 5), 0);
  const int w = grey.cols, h = grey.rows;
  const Vec2 centre((w - 1) / 2.0, (h - 1) / 2.0);
  auto sample = [&](const Vec2& p) {
    const int x = std::clamp(static_cast<int>(std::lround(p.x())), 0, w - 1);
    const int y = std::clamp(static_cast<int>(std::lround(p.y())), 0, h - 1);
    return static_cast<double>(grey.at<uint8_t>(y, x));
  };
  std::vector<Vec2> pts;
  for (int i = 0; i < o.num_rays; ++i) {
    const double phi = 2 * M_PI * i / o.num_rays;
    const Vec2 dir(std::cos(phi), std::sin(phi));
    // Distance from the centre to the image border along dir.
    double t_max = 1e30;
    if (std::abs(dir.x()) > 1e-12) t_max = std::min(t_max, ((w - 1) / 2.0) / std::abs(dir.x()));
    if (std::abs(dir.y()) > 1e-12) t_max = std::min(t_max, ((h - 1) / 2.0) / std::abs(dir.y()));
    const double step = 0.5;
    double prev_v = -1, prev_t = t_max;
    for (double t = t_max; t > 0; t -= step) {
      const double v = sample(centre + t * dir);
      if (v > o.threshold) {
        if (prev_v >= 0) {  // dark → lit crossing strictly inside the image
          const double a = (o.threshold - prev_v) / std::max(v - prev_v, 1e-9);
          pts.push_back(centre + (prev_t - a * step) * dir);
        }
        break;
      }
      prev_v = v;
      prev_t = t;
    }
  }
  EndoscopeCircle none;
  if (pts.size() < static_cast<size_t>(o.min_ray_fraction * o.num_rays) || pts.size() < 8) {
    return none;
  }
  // RANSAC over 3-point circles (fixed seed: deterministic), then least squares on inliers.
  std::mt19937 rng(12345);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(pts.size()) - 1);
  std::vector<int> best;
  for (int it = 0; it < 300; ++it) {
    std::vector<int> idx = {pick(rng), pick(rng), pick(rng)};
    Vec2 c;
    double r;
    if (idx[0] == idx[1] || idx[1] == idx[2] || idx[0] == idx[2]) continue;
    if (!FitCircle(pts, idx, &c, &r)) continue;
    std::vector<int> inl;
    for (int j = 0; j < static_cast<int>(pts.size()); ++j) {
      if (std::abs((pts[j] - c).norm() - r) < o.inlier_px) inl.push_back(j);
    }
    if (inl.size() > best.size()) best = std::move(inl);
  }
  Vec2 c;
  double r;
  for (int round = 0; round < 3; ++round) {
    if (!FitCircle(pts, best, &c, &r)) return none;
    std::vector<int> inl;
    for (int j = 0; j < static_cast<int>(pts.size()); ++j) {
      if (std::abs((pts[j] - c).norm() - r) < o.inlier_px) inl.push_back(j);
    }
    best = std::move(inl);
  }
  if (best.size() < static_cast<size_t>(o.min_ray_fraction * o.num_rays) ||
      !FitCircle(pts, best, &c, &r)) {
    return none;
  }
  return EndoscopeCircle{c.x(), c.y(), r};
}

bool PreprocessorOptions::Check() const {
  PERSEUS_CHECK(
      output_width > 0 && output_height > 0 && output_width % 8 == 0 && output_height % 8 == 0,
      "preprocessor: output size must be positive multiples of 8, found {}x{}", output_width,
      output_height);
  PERSEUS_CHECK(balance >= 0 && balance <= 1, "preprocessor: balance in [0, 1], found {}", balance);
  PERSEUS_CHECK(crop_margin >= 0 && crop_margin < 0.5,
                "preprocessor: crop_margin in [0, 0.5), found {}", crop_margin);
  PERSEUS_CHECK(max_half_fov_deg > 1 && max_half_fov_deg < 89,
                "preprocessor: max_half_fov_deg in (1, 89), found {}", max_half_fov_deg);
  PERSEUS_CHECK_GE(prefilter_above, 1.0, "preprocessor: prefilter_above");
  PERSEUS_CHECK(!circle.valid() || (std::isfinite(circle.cx) && std::isfinite(circle.cy)),
                "preprocessor: circle centre not finite");
  return true;
}

Preprocessor::Preprocessor(const CameraModel& raw, const PreprocessorOptions& options)
    : options_(options), raw_camera_(raw.Clone()) {
  options_.Check();
  const int W = options_.output_width, H = options_.output_height;
  const double aspect = static_cast<double>(W) / H;

  // Centre of the valid region, in the rectified (normalised) image plane.
  const Vec2 centre_raw = options_.circle.valid()
                              ? Vec2(options_.circle.cx, options_.circle.cy)
                              : Vec2((raw.width() - 1) / 2.0, (raw.height() - 1) / 2.0);
  PERSEUS_CHECK(RawPixelValid(centre_raw),
                "preprocessor: the circle centre ({:.1f}, {:.1f}) is outside the {}x{} raw image",
                centre_raw.x(), centre_raw.y(), raw.width(), raw.height());
  Eigen::Vector3d b;
  PERSEUS_CHECK(raw.Unproject(centre_raw, &b) && b.z() > 1e-6,
                "preprocessor: the centre of the view is outside the camera's field of view");
  const Vec2 c(b.x() / b.z(), b.y() / b.z());

  auto norm_valid = [&](double x, double y) {
    Vec2 p;
    return raw.Project(Eigen::Vector3d(x, y, 1.0), &p) && RawPixelValid(p);
  };
  // Is every point on the rectangle of half-height s (half-width aspect·s) valid?
  auto rect_valid = [&](double s) {
    const int n = 256;
    for (int i = 0; i <= n; ++i) {
      const double f = -1.0 + 2.0 * i / n;
      const double hx = aspect * s, hy = s;
      if (!norm_valid(c.x() + f * hx, c.y() - hy) || !norm_valid(c.x() + f * hx, c.y() + hy) ||
          !norm_valid(c.x() - hx, c.y() + f * hy) || !norm_valid(c.x() + hx, c.y() + f * hy)) {
        return false;
      }
    }
    return true;
  };
  const double s_cap = std::tan(options_.max_half_fov_deg * M_PI / 180.0) / std::max(aspect, 1.0);
  double s0;
  if (rect_valid(s_cap)) {
    s0 = s_cap;
  } else {
    double lo = s_cap * 1e-3, hi = s_cap;
    PERSEUS_CHECK(rect_valid(lo),
                  "preprocessor: no valid field of view around the centre (check the circle and "
                  "the camera)");
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (lo + hi);
      (rect_valid(mid) ? lo : hi) = mid;
    }
    s0 = lo;
  }
  // Smallest rectangle containing every valid raw pixel: walk the boundary of the valid region.
  double s1 = s0;
  {
    const int n = 720;
    const double rw = raw.width() - 1, rh = raw.height() - 1;
    for (int i = 0; i < n; ++i) {
      const double phi = 2 * M_PI * i / n;
      const Vec2 dir(std::cos(phi), std::sin(phi));
      // Farthest valid raw pixel along dir from centre_raw (the region is star-shaped).
      double t_max = 1e30;
      if (dir.x() > 1e-12) t_max = std::min(t_max, (rw - centre_raw.x()) / dir.x());
      if (dir.x() < -1e-12) t_max = std::min(t_max, -centre_raw.x() / dir.x());
      if (dir.y() > 1e-12) t_max = std::min(t_max, (rh - centre_raw.y()) / dir.y());
      if (dir.y() < -1e-12) t_max = std::min(t_max, -centre_raw.y() / dir.y());
      if (options_.circle.valid()) {
        t_max = std::min(t_max, options_.circle.radius * (1.0 - options_.crop_margin));
      }
      Eigen::Vector3d ray;
      if (!raw.Unproject(centre_raw + t_max * dir, &ray) || ray.z() <= 1e-6) {
        s1 = s_cap;
        break;
      }
      const Vec2 m(ray.x() / ray.z(), ray.y() / ray.z());
      s1 = std::max({s1, std::abs(m.x() - c.x()) / aspect, std::abs(m.y() - c.y())});
    }
    s1 = std::clamp(s1, s0, s_cap);
  }
  const double s = s0 + options_.balance * (s1 - s0);
  const double f = H / (2.0 * s);
  output_camera_ = std::make_unique<PinholeCamera>(W, H, f, f, (W - 1) / 2.0 - f * c.x(),
                                                   (H - 1) / 2.0 - f * c.y());

  // Raw pixels per output pixel at the centre, and the anti-aliasing pre-shrink.
  {
    Vec2 p0, p1, p2;
    const double u = (W - 1) / 2.0, v = (H - 1) / 2.0;
    if (OutputToRaw({u, v}, &p0) && OutputToRaw({u + 1, v}, &p1) && OutputToRaw({u, v + 1}, &p2)) {
      scale_ = 0.5 * ((p1 - p0).norm() + (p2 - p0).norm());
    }
    prefilter_ = scale_ > options_.prefilter_above ? static_cast<int>(std::floor(scale_)) : 1;
  }

  // The one remap table: output pixel → raw pixel.
  map_x_.create(H, W, CV_32F);
  map_y_.create(H, W, CV_32F);
  valid_mask_ = cv::Mat::zeros(H, W, CV_8U);
  cv::Mat pre_x(H, W, CV_32F), pre_y(H, W, CV_32F);
  const double k = prefilter_;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      Vec2 p;
      const bool ok = OutputToRaw(Vec2(u, v), &p) && RawPixelValid(p);
      if (ok) {
        map_x_.at<float>(v, u) = static_cast<float>(p.x());
        map_y_.at<float>(v, u) = static_cast<float>(p.y());
        pre_x.at<float>(v, u) = static_cast<float>((p.x() + 0.5) / k - 0.5);
        pre_y.at<float>(v, u) = static_cast<float>((p.y() + 0.5) / k - 0.5);
        valid_mask_.at<uint8_t>(v, u) = 255;
      } else {
        map_x_.at<float>(v, u) = map_y_.at<float>(v, u) = kOutside;
        pre_x.at<float>(v, u) = pre_y.at<float>(v, u) = kOutside;
      }
    }
  }
  cv::convertMaps(pre_x, pre_y, map_fixed_xy_, map_fixed_frac_, CV_16SC2, false);
}

bool Preprocessor::RawPixelValid(const Vec2& p) const {
  if (!(p.x() >= 0 && p.y() >= 0 && p.x() <= raw_camera_->width() - 1 &&
        p.y() <= raw_camera_->height() - 1)) {
    return false;
  }
  if (!options_.circle.valid()) return true;
  const double r = options_.circle.radius * (1.0 - options_.crop_margin);
  return (p - Vec2(options_.circle.cx, options_.circle.cy)).squaredNorm() <= r * r;
}

bool Preprocessor::OutputToRaw(const Vec2& out_px, Vec2* raw_px) const {
  Eigen::Vector3d ray;
  if (!output_camera_->Unproject(out_px, &ray)) return false;
  return raw_camera_->Project(ray, raw_px);
}

bool Preprocessor::RawToOutput(const Vec2& raw_px, Vec2* out_px) const {
  Eigen::Vector3d ray;
  if (!raw_camera_->Unproject(raw_px, &ray) || ray.z() <= 1e-9) return false;
  return output_camera_->Project(ray, out_px);
}

void Preprocessor::CheckRawSize(const cv::Mat& m, const char* what) const {
  PERSEUS_CHECK(!m.empty(), "preprocessor: empty {}", what);
  if (m.cols != raw_camera_->width() || m.rows != raw_camera_->height()) {
    PERSEUS_THROW_INPUT("preprocessor: the {} is {}x{} but the camera calibration is {}x{}", what,
                        m.cols, m.rows, raw_camera_->width(), raw_camera_->height());
  }
}

cv::Mat Preprocessor::Prefiltered(const cv::Mat& raw) const {
  if (prefilter_ == 1) return raw;
  const int k = prefilter_;
  const cv::Mat roi = raw(cv::Rect(0, 0, raw.cols / k * k, raw.rows / k * k));
  cv::Mat small;
  cv::resize(roi, small, cv::Size(roi.cols / k, roi.rows / k), 0, 0, cv::INTER_AREA);
  return small;
}

Preprocessor::Frame Preprocessor::Process(const cv::Mat& raw_image) const {
  CheckRawSize(raw_image, "frame");
  Frame frame;
  cv::remap(Prefiltered(raw_image), frame.image, map_fixed_xy_, map_fixed_frac_, cv::INTER_LINEAR,
            cv::BORDER_CONSTANT, cv::Scalar::all(0));
  frame.valid_mask = valid_mask_;
  return frame;
}

cv::Mat Preprocessor::ProcessDepth(const cv::Mat& raw_depth) const {
  CheckRawSize(raw_depth, "depth map");
  PERSEUS_CHECK(raw_depth.channels() == 1, "preprocessor: depth map must have one channel");
  cv::Mat out;
  cv::remap(raw_depth, out, map_x_, map_y_, cv::INTER_NEAREST, cv::BORDER_CONSTANT,
            cv::Scalar::all(0));
  return out;
}

cv::Mat Preprocessor::ProcessLabels(const cv::Mat& raw_labels) const {
  CheckRawSize(raw_labels, "label map");
  PERSEUS_CHECK(raw_labels.type() == CV_8U, "preprocessor: label map must be CV_8U");
  cv::Mat out;
  cv::remap(raw_labels, out, map_x_, map_y_, cv::INTER_NEAREST, cv::BORDER_CONSTANT,
            cv::Scalar::all(0));
  return out;
}

void Preprocessor::BuildInverse() const {
  std::call_once(inverse_once_, [this] {
    const int w = raw_camera_->width(), h = raw_camera_->height();
    inv_x_.create(h, w, CV_32F);
    inv_y_.create(h, w, CV_32F);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        Vec2 q;
        const bool ok = RawPixelValid(Vec2(x, y)) && RawToOutput(Vec2(x, y), &q);
        inv_x_.at<float>(y, x) = ok ? static_cast<float>(q.x()) : kOutside;
        inv_y_.at<float>(y, x) = ok ? static_cast<float>(q.y()) : kOutside;
      }
    }
  });
}

cv::Mat Preprocessor::UnprocessDepth(const cv::Mat& output_depth) const {
  PERSEUS_CHECK(
      output_depth.cols == options_.output_width && output_depth.rows == options_.output_height,
      "preprocessor: output map is {}x{}, expected {}x{}", output_depth.cols, output_depth.rows,
      options_.output_width, options_.output_height);
  BuildInverse();
  cv::Mat out;
  cv::remap(output_depth, out, inv_x_, inv_y_, cv::INTER_NEAREST, cv::BORDER_CONSTANT,
            cv::Scalar::all(0));
  return out;
}

cv::Mat Preprocessor::UnprocessLabels(const cv::Mat& output_labels) const {
  PERSEUS_CHECK(output_labels.type() == CV_8U, "preprocessor: label map must be CV_8U");
  return UnprocessDepth(output_labels);
}

cv::Mat Preprocessor::UnprocessImage(const cv::Mat& output_image) const {
  PERSEUS_CHECK(
      output_image.cols == options_.output_width && output_image.rows == options_.output_height,
      "preprocessor: output image is {}x{}, expected {}x{}", output_image.cols, output_image.rows,
      options_.output_width, options_.output_height);
  BuildInverse();
  cv::Mat out;
  cv::remap(output_image, out, inv_x_, inv_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar::all(0));
  return out;
}

cv::Mat Preprocessor::RawValidMask() const {
  const int w = raw_camera_->width(), h = raw_camera_->height();
  cv::Mat m = cv::Mat::zeros(h, w, CV_8U);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (RawPixelValid(Vec2(x, y))) m.at<uint8_t>(y, x) = 255;
    }
  }
  return m;
}

}  // namespace perseus

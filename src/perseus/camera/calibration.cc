#include "perseus/camera/calibration.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <regex>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include "perseus/camera/calibration_io.h"
#include "perseus/util/check.h"
#include "perseus/util/logging.h"
#include "perseus/util/statistics.h"

namespace perseus {
namespace {

cv::Mat ToGrey(const cv::Mat& image) {
  PERSEUS_CHECK(!image.empty() && image.depth() == CV_8U,
                "checkerboard: expected a non-empty 8-bit image");
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else if (image.channels() == 4) {
    cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  } else {
    grey = image;
  }
  return grey;
}

std::vector<cv::Point3d> BoardPoints(const CheckerboardOptions& b) {
  std::vector<cv::Point3d> pts;
  for (int j = 0; j < b.rows; ++j) {
    for (int i = 0; i < b.cols; ++i) pts.emplace_back(i * b.square_size, j * b.square_size, 0.0);
  }
  return pts;
}

// One run of the chosen OpenCV calibration on the given views.
struct Solve {
  cv::Matx33d K;
  cv::Mat D;
  std::vector<cv::Vec3d> rvecs, tvecs;
};

Solve RunCalibration(const CalibrationOptions& o, const cv::Size& size,
                     const std::vector<std::vector<cv::Point2f>>& corners, bool check_cond,
                     bool fix_high_order) {
  const std::vector<cv::Point3d> board = BoardPoints(o.board);
  Solve s;
  if (o.model == CameraModelType::kFisheye) {
    std::vector<std::vector<cv::Point3d>> obj(corners.size(), board);
    std::vector<std::vector<cv::Point2d>> img;
    for (const auto& c : corners) img.emplace_back(c.begin(), c.end());
    int flags = cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW;
    if (check_cond) flags |= cv::fisheye::CALIB_CHECK_COND;
    if (fix_high_order) flags |= cv::fisheye::CALIB_FIX_K3 | cv::fisheye::CALIB_FIX_K4;
    cv::Mat K, D;
    cv::fisheye::calibrate(
        obj, img, size, K, D, s.rvecs, s.tvecs, flags,
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-12));
    s.K = K;
    s.D = D.reshape(1, 1).clone();
  } else {
    std::vector<std::vector<cv::Point3f>> obj;
    for (size_t i = 0; i < corners.size(); ++i) obj.emplace_back(board.begin(), board.end());
    cv::Mat K, D;
    std::vector<cv::Mat> rvecs, tvecs;
    cv::calibrateCamera(
        obj, corners, size, K, D, rvecs, tvecs, 0,
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-12));
    s.K = K;
    s.D = D.reshape(1, 1).clone();
    for (size_t i = 0; i < rvecs.size(); ++i) {
      s.rvecs.emplace_back(rvecs[i]);
      s.tvecs.emplace_back(tvecs[i]);
    }
  }
  return s;
}

std::vector<cv::Point2f> Reproject(const CalibrationOptions& o, const Solve& s, size_t view) {
  const std::vector<cv::Point3d> board = BoardPoints(o.board);
  std::vector<cv::Point2d> proj;
  if (o.model == CameraModelType::kFisheye) {
    cv::fisheye::projectPoints(board, proj, s.rvecs[view], s.tvecs[view], s.K, s.D);
  } else {
    cv::projectPoints(board, s.rvecs[view], s.tvecs[view], s.K, s.D, proj);
  }
  return std::vector<cv::Point2f>(proj.begin(), proj.end());
}

double Rms(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const cv::Point2f d = a[i] - b[i];
    s += d.x * d.x + d.y * d.y;
  }
  return std::sqrt(s / std::max<size_t>(a.size(), 1));
}

// Index of the view OpenCV's fisheye CALIB_CHECK_COND complained about, or -1.
int IllConditionedView(const cv::Exception& e) {
  static const std::regex re("Ill-conditioned matrix for input array (\\d+)");
  std::smatch m;
  const std::string msg = e.what();
  if (std::regex_search(msg, m, re)) return std::stoi(m[1]);
  return -1;
}

}  // namespace

bool CheckerboardOptions::Check() const {
  PERSEUS_CHECK(cols >= 3 && rows >= 3, "board: expected at least 3x3 inner corners, found {}x{}",
                cols, rows);
  PERSEUS_CHECK(square_size > 0 && std::isfinite(square_size),
                "board: square size must be positive (mm), found {}", square_size);
  PERSEUS_CHECK(use_sector_detector || use_classic_fallback,
                "board: at least one corner detector must be enabled");
  PERSEUS_CHECK_GE(upscale_below, 0, "board: upscale_below");
  return true;
}

void ParseBoardSize(const std::string& text, CheckerboardOptions* board, const std::string& what) {
  static const std::regex re("^\\s*(\\d+)\\s*[xX]\\s*(\\d+)\\s*$");
  std::smatch m;
  if (!std::regex_match(text, m, re)) {
    PERSEUS_THROW_INPUT("{}: expected inner corners as COLSxROWS (e.g. 9x6), found '{}'", what,
                        text);
  }
  board->cols = std::stoi(m[1]);
  board->rows = std::stoi(m[2]);
  PERSEUS_CHECK(board->cols >= 3 && board->rows >= 3,
                "{}: expected at least 3x3 inner corners, found '{}'", what, text);
}

bool CalibrationOptions::Check() const {
  board.Check();
  PERSEUS_CHECK_GE(min_views, 3, "calibration: min_views");
  PERSEUS_CHECK_GT(outlier_factor, 1.0, "calibration: outlier_factor");
  PERSEUS_CHECK_GE(min_outlier_rms_px, 0.0, "calibration: min_outlier_rms_px");
  PERSEUS_CHECK_GE(max_outlier_rounds, 0, "calibration: max_outlier_rounds");
  PERSEUS_CHECK_GE(duplicate_px, 0.0, "calibration: duplicate_px");
  PERSEUS_CHECK_GE(duplicate_grey, 0.0, "calibration: duplicate_grey");
  PERSEUS_CHECK(min_board_area >= 0 && min_board_area < 1, "calibration: min_board_area in [0, 1)");
  PERSEUS_CHECK(min_coverage >= 0 && min_coverage <= 1, "calibration: min_coverage in [0, 1]");
  PERSEUS_CHECK(full_model_min_reach >= 0 && full_model_min_reach <= 1,
                "calibration: full_model_min_reach in [0, 1]");
  PERSEUS_CHECK(min_edge_coverage >= 0 && min_edge_coverage <= 1,
                "calibration: min_edge_coverage in [0, 1]");
  return true;
}

BoardDetection DetectCheckerboard(const cv::Mat& image, const CheckerboardOptions& o) {
  o.Check();
  const cv::Mat grey = ToGrey(image);
  const cv::Size pattern(o.cols, o.rows);
  BoardDetection det;
  {
    cv::Mat lap;
    cv::Laplacian(grey, lap, CV_32F);
    cv::Scalar mean, sd;
    cv::meanStdDev(lap, mean, sd);
    det.sharpness = sd[0] * sd[0];
  }
  const bool upscale = std::min(grey.cols, grey.rows) < o.upscale_below;
  cv::Mat big;
  if (upscale) cv::resize(grey, big, cv::Size(), 2.0, 2.0, cv::INTER_CUBIC);
  // Corners found in the doubled image, in original pixel coordinates (pixel centres).
  auto from_big = [](std::vector<cv::Point2f>* c) {
    for (cv::Point2f& p : *c)
      p = cv::Point2f((p.x + 0.5f) / 2.0f - 0.5f, (p.y + 0.5f) / 2.0f - 0.5f);
  };
  // The classic detector first: it takes a millisecond when it succeeds and fails quickly; the
  // sector-based detector (about 0.3 s at 320x320, over 1 s at twice that) then catches the
  // blurred, low-contrast and strongly distorted boards the classic one misses. Both results
  // are refined the same way below, so the order changes only the speed.
  std::vector<cv::Point2f> corners;
  auto attempt = [&](bool sector, bool doubled) {
    if (det.found || (doubled && !upscale)) return;
    const cv::Mat& img = doubled ? big : grey;
    const bool ok =
        sector ? cv::findChessboardCornersSB(
                     img, pattern, corners,
                     cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY)
               : cv::findChessboardCorners(img, pattern, corners,
                                           cv::CALIB_CB_ADAPTIVE_THRESH |
                                               cv::CALIB_CB_NORMALIZE_IMAGE |
                                               cv::CALIB_CB_FILTER_QUADS);
    if (!ok) return;
    if (doubled) from_big(&corners);
    det.found = true;
    det.method = std::string(sector ? "sector" : "classic") + (doubled ? " x2" : "");
  };
  if (o.use_classic_fallback) {
    attempt(false, false);
    attempt(false, true);
  }
  if (o.use_sector_detector) {
    attempt(true, false);
    if (o.sector_upscaled) attempt(true, true);
  }
  if (det.found) {
    // Sub-pixel refinement for both detectors: the sector detector's own estimate is biased by
    // up to ~0.8 px at the outer corners of small, blurred boards. The window stays inside the
    // smallest square.
    double spacing = 1e30;
    for (int j = 0; j < o.rows; ++j) {
      for (int i = 0; i < o.cols; ++i) {
        const cv::Point2f& p = corners[j * o.cols + i];
        if (i + 1 < o.cols) spacing = std::min(spacing, cv::norm(corners[j * o.cols + i + 1] - p));
        if (j + 1 < o.rows)
          spacing = std::min(spacing, cv::norm(corners[(j + 1) * o.cols + i] - p));
      }
    }
    const int win = std::clamp(static_cast<int>(0.4 * spacing), 2, 6);
    cv::cornerSubPix(grey, corners, cv::Size(win, win), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-4));
    det.corners = std::move(corners);
  } else {
    det.reason = fmt::format("no {}x{} checkerboard found", o.cols, o.rows);
    if (det.sharpness < 20)
      det.reason += fmt::format(" (blurred: sharpness {:.1f})", det.sharpness);
  }
  return det;
}

CheckerboardCalibrator::CheckerboardCalibrator(const CalibrationOptions& options)
    : options_(options) {
  options_.Check();
}

void CheckerboardCalibrator::CheckSize(const std::string& name, const cv::Size& size) {
  if (image_size_.empty()) {
    image_size_ = size;
    return;
  }
  if (size != image_size_) {
    PERSEUS_THROW_INPUT("{}: image is {}x{} but the previous images are {}x{}", name, size.width,
                        size.height, image_size_.width, image_size_.height);
  }
}

CalibrationView& CheckerboardCalibrator::Record(CalibrationView view) {
  if (!view.corners.empty()) {
    const double area = cv::contourArea(std::vector<cv::Point2f>{
        view.corners.front(), view.corners[options_.board.cols - 1], view.corners.back(),
        view.corners[view.corners.size() - options_.board.cols]});
    if (area < options_.min_board_area * image_size_.area()) {
      view.status =
          fmt::format("board too small ({:.2f}% of the image)", 100.0 * area / image_size_.area());
    } else {
      // Near-duplicate of an earlier accepted view?
      for (const CalibrationView& other : views_) {
        if (other.status != "used") continue;
        double sum = 0;
        for (size_t i = 0; i < view.corners.size(); ++i) {
          sum += cv::norm(view.corners[i] - other.corners[i]);
        }
        if (sum / view.corners.size() < options_.duplicate_px) {
          view.status = "near-duplicate of " + other.name;
          break;
        }
      }
    }
    if (view.status.empty()) view.status = "used";
  }
  views_.push_back(std::move(view));
  return views_.back();
}

const CalibrationView& CheckerboardCalibrator::AddImage(const std::string& name,
                                                        const cv::Mat& image) {
  const cv::Mat grey = ToGrey(image);
  CheckSize(name, grey.size());
  if (max_image_.empty()) {
    max_image_ = grey.clone();
  } else {
    cv::max(max_image_, grey, max_image_);
  }
  CalibrationView view;
  view.name = name;
  cv::Mat thumb;
  cv::resize(grey, thumb, cv::Size(64, std::max(1, 64 * grey.rows / grey.cols)), 0, 0,
             cv::INTER_AREA);
  thumb.convertTo(thumb, CV_32F);
  if (!last_thumb_.empty() && !views_.empty() &&
      cv::norm(thumb, last_thumb_, cv::NORM_L1) / thumb.total() < options_.duplicate_grey) {
    last_thumb_ = thumb;
    view.status = "near-duplicate of " + views_.back().name + " (image unchanged)";
    views_.push_back(std::move(view));
    return views_.back();
  }
  last_thumb_ = thumb;
  const BoardDetection det = DetectCheckerboard(grey, options_.board);
  if (det.found) {
    view.corners = det.corners;
    view.method = det.method;
  } else {
    view.status = det.reason;
  }
  const CalibrationView& v = Record(std::move(view));
  PERSEUS_LOG_DEBUG("{}: {}{}", name, v.status, v.method.empty() ? "" : " (" + v.method + ")");
  return v;
}

const CalibrationView& CheckerboardCalibrator::AddCorners(const std::string& name,
                                                          const cv::Size& image_size,
                                                          const std::vector<cv::Point2f>& corners) {
  CheckSize(name, image_size);
  PERSEUS_CHECK(corners.empty() || corners.size() == static_cast<size_t>(options_.board.cols *
                                                                         options_.board.rows),
                "{}: expected {} corners, found {}", name,
                options_.board.cols * options_.board.rows, corners.size());
  CalibrationView view;
  view.name = name;
  view.corners = corners;
  view.method = "given";
  if (corners.empty()) view.status = "no corners given";
  return Record(std::move(view));
}

CalibrationResult CheckerboardCalibrator::Calibrate() const {
  CalibrationResult result;
  result.views = views_;
  std::vector<CalibrationView>& views = result.views;
  auto active = [&] {
    std::vector<int> idx;
    for (int i = 0; i < static_cast<int>(views.size()); ++i) {
      if (views[i].status == "used") idx.push_back(i);
    }
    return idx;
  };
  auto require_views = [&](const std::vector<int>& idx) {
    if (static_cast<int>(idx.size()) >= options_.min_views) return;
    int with_board = 0;
    for (const CalibrationView& v : views) with_board += !v.corners.empty();
    std::string why;
    for (const CalibrationView& v : views) {
      if (v.status != "used" && why.size() < 300) why += "; " + v.name + ": " + v.status;
    }
    PERSEUS_THROW_INPUT(
        "calibration: the {}x{} board was found in {} of {} images and {} views are usable, "
        "need at least {}{}",
        options_.board.cols, options_.board.rows, with_board, views.size(), idx.size(),
        options_.min_views, why);
  };
  PERSEUS_CHECK(!views.empty(), "calibration: no images given");

  // The field of view (for the coverage and the reach of the corners).
  result.circle = options_.circle;
  if (!result.circle.valid() && !max_image_.empty()) {
    result.circle = DetectEndoscopeCircle(max_image_);
  }
  Vec2 centre((image_size_.width - 1) / 2.0, (image_size_.height - 1) / 2.0);
  double radius = 0.5 * std::hypot(image_size_.width, image_size_.height);
  if (result.circle.valid()) {
    centre = Vec2(result.circle.cx, result.circle.cy);
    radius = result.circle.radius;
  }
  // Corners that never reach the outer field of view leave the highest-order distortion terms
  // unconstrained: they then fit the centre and extrapolate wildly towards the rim, so they
  // are fixed at zero.
  // Reach: the distance of a corner from the centre over the distance from the centre to the
  // edge of the field of view (circle and image border) in the corner's direction.
  auto edge_distance = [&](const Vec2& dir) {
    double t = result.circle.valid() ? radius : 1e30;
    const double w = image_size_.width - 1, h = image_size_.height - 1;
    if (dir.x() > 1e-12) t = std::min(t, (w - centre.x()) / dir.x());
    if (dir.x() < -1e-12) t = std::min(t, -centre.x() / dir.x());
    if (dir.y() > 1e-12) t = std::min(t, (h - centre.y()) / dir.y());
    if (dir.y() < -1e-12) t = std::min(t, -centre.y() / dir.y());
    return std::max(t, 1.0);
  };
  double reach = 0;
  for (int i : active()) {
    for (const cv::Point2f& p : views[i].corners) {
      const Vec2 d = Vec2(p.x, p.y) - centre;
      if (d.norm() > 1e-9) reach = std::max(reach, d.norm() / edge_distance(d.normalized()));
    }
  }
  const bool fix_high_order = reach < options_.full_model_min_reach;
  if (fix_high_order) {
    result.warnings.push_back(
        fmt::format("the corners reach only {:.0f}% of the way to the edge of the field of view: "
                    "{} fixed at 0",
                    100 * reach, options_.model == CameraModelType::kFisheye ? "k3 and k4" : "k3"));
  }

  Solve solve;
  std::vector<int> idx = active();
  for (int round = 0;; ++round) {
    std::vector<std::vector<cv::Point2f>> corners;
    // Solve, dropping the views the fisheye conditioning check names.
    bool solved = false;
    while (!solved) {
      require_views(idx);
      corners.clear();
      for (int i : idx) corners.push_back(views[i].corners);
      try {
        solve = RunCalibration(options_, image_size_, corners, true, fix_high_order);
        solved = true;
      } catch (const cv::Exception& e) {
        const int bad = IllConditionedView(e);
        if (bad >= 0 && bad < static_cast<int>(idx.size())) {
          views[idx[bad]].status = "ill-conditioned (board nearly edge-on, too small or too close)";
          idx.erase(idx.begin() + bad);
          continue;
        }
        // A failure that names no view: find the one whose removal lets the solve succeed.
        int culprit = -1;
        for (size_t k = 0; k < idx.size() && culprit < 0; ++k) {
          std::vector<std::vector<cv::Point2f>> rest;
          for (size_t m = 0; m < idx.size(); ++m) {
            if (m != k) rest.push_back(views[idx[m]].corners);
          }
          try {
            RunCalibration(options_, image_size_, rest, true, fix_high_order);
            culprit = static_cast<int>(k);
          } catch (const cv::Exception&) {
          }
        }
        if (culprit < 0) {
          PERSEUS_THROW_INPUT("calibration: OpenCV's solver failed on {} views ({})", idx.size(),
                              e.what());
        }
        views[idx[culprit]].status = "calibration fails with this view (degenerate board pose)";
        idx.erase(idx.begin() + culprit);
      }
    }
    // Per-view errors; drop outliers and solve again.
    std::vector<double> rms;
    for (size_t k = 0; k < idx.size(); ++k) {
      views[idx[k]].reprojected = Reproject(options_, solve, k);
      views[idx[k]].rms_px = Rms(views[idx[k]].corners, views[idx[k]].reprojected);
      rms.push_back(views[idx[k]].rms_px);
    }
    const double threshold =
        std::max(options_.outlier_factor * Median(rms), options_.min_outlier_rms_px);
    std::vector<int> keep;
    for (size_t k = 0; k < idx.size(); ++k) {
      if (rms[k] > threshold && round < options_.max_outlier_rounds) {
        views[idx[k]].status = fmt::format("outlier: RMS {:.3f} px > {:.3f} px", rms[k], threshold);
      } else {
        keep.push_back(idx[k]);
      }
    }
    if (keep.size() == idx.size()) break;
    idx = keep;
  }

  // The result.
  Eigen::Matrix3d K;
  cv::cv2eigen(cv::Mat(solve.K), K);
  K(0, 1) = 0.0;
  Eigen::VectorXd D(solve.D.cols);
  for (int i = 0; i < solve.D.cols; ++i) D[i] = solve.D.at<double>(0, i);
  result.camera = CreateCamera(options_.model == CameraModelType::kFisheye ? "fisheye" : "pinhole",
                               image_size_.width, image_size_.height, K, D, "calibration");
  double sum = 0;
  size_t n = 0;
  for (int i : idx) {
    views[i].used = true;
    for (size_t c = 0; c < views[i].corners.size(); ++c) {
      const cv::Point2f d = views[i].corners[c] - views[i].reprojected[c];
      sum += d.x * d.x + d.y * d.y;
      ++n;
    }
  }
  for (CalibrationView& v : views) {
    if (!v.used) v.reprojected.clear();
  }
  result.rms_px = std::sqrt(sum / std::max<size_t>(n, 1));
  result.num_used = static_cast<int>(idx.size());

  // Coverage of the field of view.
  cv::Mat fov = cv::Mat::zeros(image_size_, CV_8U);
  if (result.circle.valid()) {
    cv::circle(fov, cv::Point(cvRound(centre.x()), cvRound(centre.y())), cvRound(radius),
               cv::Scalar(255), cv::FILLED);
  } else {
    fov.setTo(255);
  }
  cv::Mat hulls = cv::Mat::zeros(image_size_, CV_8U);
  constexpr int kSectors = 16;
  std::vector<bool> sector_hit(kSectors, false), sector_exists(kSectors, false);
  auto sector_of = [&](double x, double y, bool* in_ring) {
    const Vec2 d = Vec2(x, y) - centre;
    *in_ring = d.norm() > 0.7 * radius && d.norm() <= radius;
    const double a = std::atan2(d.y(), d.x()) + M_PI;
    return std::min(kSectors - 1, static_cast<int>(a / (2 * M_PI) * kSectors));
  };
  for (int i : idx) {
    std::vector<cv::Point> hull_pts;
    std::vector<cv::Point2f> hull;
    cv::convexHull(views[i].corners, hull);
    for (const cv::Point2f& p : hull) hull_pts.emplace_back(cvRound(p.x), cvRound(p.y));
    cv::fillConvexPoly(hulls, hull_pts, cv::Scalar(255));
    for (const cv::Point2f& p : views[i].corners) {
      bool ring;
      const int s = sector_of(p.x, p.y, &ring);
      if (ring) sector_hit[s] = true;
    }
  }
  for (int y = 0; y < fov.rows; y += 2) {
    for (int x = 0; x < fov.cols; x += 2) {
      if (!fov.at<uint8_t>(y, x)) continue;
      bool ring;
      const int s = sector_of(x, y, &ring);
      if (ring) sector_exists[s] = true;
    }
  }
  cv::Mat covered;
  cv::bitwise_and(hulls, fov, covered);
  result.coverage =
      static_cast<double>(cv::countNonZero(covered)) / std::max(1, cv::countNonZero(fov));
  int exists = 0, hit = 0;
  for (int s = 0; s < kSectors; ++s) {
    exists += sector_exists[s];
    hit += sector_exists[s] && sector_hit[s];
  }
  result.edge_coverage = exists > 0 ? static_cast<double>(hit) / exists : 0.0;
  if (result.coverage < options_.min_coverage) {
    result.warnings.push_back(fmt::format(
        "the boards cover only {:.0f}% of the field of view (want {:.0f}%): add views with the "
        "board in the uncovered parts",
        100 * result.coverage, 100 * options_.min_coverage));
  }
  if (result.edge_coverage < options_.min_edge_coverage) {
    result.warnings.push_back(fmt::format(
        "corners reach the outer ring of the field of view in only {} of {} directions: the "
        "distortion near the edge is poorly constrained; add views with the board near the edge",
        hit, exists));
  }
  return result;
}

cv::Mat CheckerboardCalibrator::DrawReport(const CalibrationResult& r) const {
  PERSEUS_CHECK(!image_size_.empty(), "calibration report: no images");
  const int scale = std::max(1, static_cast<int>(std::ceil(640.0 / image_size_.width)));
  cv::Mat bg = max_image_.empty() ? cv::Mat::zeros(image_size_, CV_8U) : max_image_;
  cv::Mat big;
  cv::resize(bg, big, cv::Size(), scale, scale, cv::INTER_LINEAR);
  cv::Mat canvas;
  cv::cvtColor(big * 0.45, canvas, cv::COLOR_GRAY2BGR);
  auto P = [&](const cv::Point2f& p) {
    return cv::Point(cvRound((p.x + 0.5f) * scale - 0.5f), cvRound((p.y + 0.5f) * scale - 0.5f));
  };
  // Board hulls of the used views, translucent.
  cv::Mat overlay = canvas.clone();
  int k = 0;
  for (const CalibrationView& v : r.views) {
    if (!v.used) continue;
    cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar((k++ * 37) % 180, 200, 255)), bgr;
    cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
    const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
    std::vector<cv::Point2f> hull;
    cv::convexHull(v.corners, hull);
    std::vector<cv::Point> pts;
    for (const cv::Point2f& p : hull) pts.push_back(P(p));
    cv::fillConvexPoly(overlay, pts, cv::Scalar(c[0], c[1], c[2]));
  }
  cv::addWeighted(overlay, 0.3, canvas, 0.7, 0, canvas);
  if (r.circle.valid()) {
    cv::circle(canvas, P(cv::Point2f(r.circle.cx, r.circle.cy)), cvRound(r.circle.radius * scale),
               cv::Scalar(0, 220, 220), 1, cv::LINE_AA);
  }
  // Residuals, magnified.
  const double mag = 20.0;
  for (const CalibrationView& v : r.views) {
    if (v.corners.empty()) continue;
    for (size_t i = 0; i < v.corners.size(); ++i) {
      if (!v.used) {
        cv::drawMarker(canvas, P(v.corners[i]), cv::Scalar(120, 120, 120), cv::MARKER_CROSS, 4);
        continue;
      }
      const cv::Point2f d = v.reprojected[i] - v.corners[i];
      cv::line(canvas, P(v.corners[i]), P(v.corners[i] + d * static_cast<float>(mag)),
               cv::Scalar(60, 60, 255), 1, cv::LINE_AA);
      cv::circle(canvas, P(v.corners[i]), 1, cv::Scalar(80, 255, 80), cv::FILLED);
    }
  }
  const std::string model = r.camera ? r.camera->name() : "?";
  const std::vector<std::string> lines = {
      fmt::format("{}  RMS {:.3f} px  {} of {} views", model, r.rms_px, r.num_used, r.views.size()),
      fmt::format("coverage {:.0f}%  edge {:.0f}%  residuals x{:.0f} (red)", 100 * r.coverage,
                  100 * r.edge_coverage, mag)};
  for (size_t i = 0; i < lines.size(); ++i) {
    cv::putText(canvas, lines[i], cv::Point(8, 20 + 20 * static_cast<int>(i)),
                cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  return canvas;
}

namespace {

// Grey level at a board point (mm), bilinear; NaN outside the image.
double GreyAt(const cv::Mat& grey, const CameraModel& camera, const SE3& cam_from_board,
              const Vec3& p) {
  Vec2 px;
  if (!camera.Project(cam_from_board * p, &px)) return std::nan("");
  if (px.x() < 0 || px.y() < 0 || px.x() > grey.cols - 2 || px.y() > grey.rows - 2) {
    return std::nan("");
  }
  cv::Mat patch;
  cv::getRectSubPix(grey, cv::Size(1, 1), cv::Point2f(px.x(), px.y()), patch, CV_32F);
  return patch.at<float>(0, 0);
}

BoardPose SolveBoardPose(const CameraModel& camera, const std::vector<cv::Point2f>& corners,
                         const CheckerboardOptions& board) {
  const std::vector<cv::Point3d> object = BoardPoints(board);
  PERSEUS_CHECK(corners.size() == object.size(),
                "board pose: expected {} corners ({}x{} board), found {}", object.size(),
                board.cols, board.rows, corners.size());
  // Normalised image coordinates of the corners' bearings: a pinhole camera with K = I.
  std::vector<cv::Point2d> normalised;
  normalised.reserve(corners.size());
  for (const cv::Point2f& c : corners) {
    Eigen::Vector3d b;
    PERSEUS_CHECK(camera.Unproject(Vec2(c.x, c.y), &b) && b.z() > 1e-6,
                  "board pose: corner ({:.1f}, {:.1f}) has no bearing in front of the camera", c.x,
                  c.y);
    normalised.emplace_back(b.x() / b.z(), b.y() / b.z());
  }
  const cv::Matx33d identity = cv::Matx33d::eye();
  cv::Vec3d rvec, tvec;
  PERSEUS_CHECK(cv::solvePnP(object, normalised, identity, cv::noArray(), rvec, tvec, false,
                             cv::SOLVEPNP_IPPE) &&
                    cv::solvePnP(object, normalised, identity, cv::noArray(), rvec, tvec, true,
                                 cv::SOLVEPNP_ITERATIVE),
                "board pose: PnP found no pose for the {} corners", corners.size());
  cv::Matx33d r;
  cv::Rodrigues(rvec, r);
  Eigen::Matrix3d R;
  cv::cv2eigen(cv::Mat(r), R);
  BoardPose pose;
  pose.cam_from_board = SE3(Eigen::Quaterniond(R), Vec3(tvec[0], tvec[1], tvec[2]));
  double sum_sq = 0.0;
  for (size_t i = 0; i < object.size(); ++i) {
    const Vec3 p = pose.cam_from_board * Vec3(object[i].x, object[i].y, object[i].z);
    Vec2 px;
    PERSEUS_CHECK(camera.Project(p, &px), "board pose: corner {} projects behind the camera", i);
    sum_sq += (px - Vec2(corners[i].x, corners[i].y)).squaredNorm();
  }
  pose.rms_px = std::sqrt(sum_sq / static_cast<double>(object.size()));
  return pose;
}

}  // namespace

BoardPose EstimateBoardPose(const CameraModel& camera, const std::vector<cv::Point2f>& corners,
                            const CheckerboardOptions& board, const cv::Mat& image) {
  BoardPose pose = SolveBoardPose(camera, corners, board);
  if (image.empty()) return pose;
  // Mean grey of the squares between inner corners that should be black and of those that
  // should be white: if the "black" ones are brighter, the detector started from the far end.
  const cv::Mat grey = ToGrey(image);
  double black = 0, white = 0;
  int nb = 0, nw = 0;
  for (int j = 0; j + 1 < board.rows; ++j) {
    for (int i = 0; i + 1 < board.cols; ++i) {
      const double g =
          GreyAt(grey, camera, pose.cam_from_board,
                 Vec3((i + 0.5) * board.square_size, (j + 0.5) * board.square_size, 0));
      if (!std::isfinite(g)) continue;
      if ((i + j) % 2 == 0) {
        black += g;
        ++nb;
      } else {
        white += g;
        ++nw;
      }
    }
  }
  PERSEUS_CHECK(nb > 0 && nw > 0, "board pose: the board's squares are outside the image");
  if (black / nb > white / nw) {
    const std::vector<cv::Point2f> reversed(corners.rbegin(), corners.rend());
    pose = SolveBoardPose(camera, reversed, board);
    pose.flipped = true;
  }
  return pose;
}

double MaxProjectionDifference(const CameraModel& a, const CameraModel& b,
                               const EndoscopeCircle& circle, int step) {
  PERSEUS_REQUIRE(step > 0);
  double worst = 0;
  for (int y = 0; y < a.height(); y += step) {
    for (int x = 0; x < a.width(); x += step) {
      if (circle.valid() && std::hypot(x - circle.cx, y - circle.cy) > circle.radius) continue;
      Eigen::Vector3d ray;
      Vec2 pb;
      if (!a.Unproject(Vec2(x, y), &ray)) continue;
      if (!b.Project(ray, &pb)) return std::numeric_limits<double>::infinity();
      worst = std::max(worst, (pb - Vec2(x, y)).norm());
    }
  }
  return worst;
}

}  // namespace perseus

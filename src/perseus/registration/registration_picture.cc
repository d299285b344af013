#include "perseus/registration/registration_picture.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "perseus/geometry/principal_axes.h"
#include "perseus/util/check.h"

namespace perseus::registration {

RegistrationTrack MakeRegistrationTrack(const Trajectory& slam, const Trajectory& base_from_ee,
                                        const SE3& ee_from_cam,
                                        const TrajectoryAlignment& alignment,
                                        const ScaleDrift* drift, int64_t smoothing_half_window_ns) {
  PERSEUS_REQUIRE(drift == nullptr || drift->base_from_slam.size() == slam.size());
  RegistrationTrack track;
  track.smoothing_half_window_s = 1e-9 * static_cast<double>(smoothing_half_window_ns);
  if (slam.size() == 0) return track;
  const int64_t t0 = slam.poses().front().t_ns;
  for (size_t i = 0; i < slam.size(); ++i) {
    const StampedPose& p = slam.poses()[i];
    const auto robot = base_from_ee.At(p.t_ns + alignment.time_offset_ns);
    if (!robot) continue;
    track.t_s.push_back(1e-9 * static_cast<double>(p.t_ns - t0));
    std::optional<Vec3> smoothed;
    if (smoothing_half_window_ns > 0) {
      smoothed = SmoothedRobotCameraPosition(base_from_ee, ee_from_cam, p.t_ns,
                                             alignment.time_offset_ns, smoothing_half_window_ns);
    }
    track.robot_mm.push_back(smoothed ? *smoothed : (*robot * ee_from_cam).translation());
    track.registered_mm.push_back(alignment.base_from_slam * p.pose.translation());
    if (drift) track.corrected_mm.push_back(drift->base_from_slam[i] * p.pose.translation());
  }
  if (drift) {
    for (size_t k = 0; k < drift->knot_t_ns.size(); ++k) {
      track.knot_t_s.push_back(1e-9 * static_cast<double>(drift->knot_t_ns[k] - t0));
      track.knot_scale.push_back(drift->knot_scale[k]);
    }
  }
  return track;
}

namespace {

const cv::Scalar kBlack(0, 0, 0), kGray(150, 150, 150), kLight(225, 225, 225);
const cv::Scalar kRobot(200, 120, 0);  // blue (BGR)
const cv::Scalar kRegistered(140, 140, 140);
const cv::Scalar kCorrected(0, 140, 255);  // orange

void Text(cv::Mat* image, const std::string& text, cv::Point at, double size = 0.45,
          const cv::Scalar& colour = kBlack, int thickness = 1) {
  cv::putText(*image, text, at, cv::FONT_HERSHEY_SIMPLEX, size, colour, thickness, cv::LINE_AA);
}

// A tick step of 1, 2 or 5 times a power of ten giving about `ticks` ticks over `range`.
double TickStep(double range, int ticks) {
  const double raw = std::max(range, 1e-12) / ticks;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10 * p;
}

// A chart's frame with its ticks and labels; maps (x, y) in data units to pixels.
struct Chart {
  cv::Rect area;
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;

  cv::Point Pixel(double x, double y) const {
    return {static_cast<int>(std::lround(area.x + (x - x0) / (x1 - x0) * area.width)),
            static_cast<int>(std::lround(area.br().y - (y - y0) / (y1 - y0) * area.height))};
  }

  void Draw(cv::Mat* image, const std::string& title, const std::string& x_label,
            const std::string& y_format) const {
    const double xs = TickStep(x1 - x0, 8), ys = TickStep(y1 - y0, 4);
    for (double y = std::ceil(y0 / ys) * ys; y <= y1 + 1e-9; y += ys) {
      const cv::Point p = Pixel(x0, y);
      cv::line(*image, p, {area.br().x, p.y}, kLight);
      const double label = std::abs(y) < 1e-9 * ys ? 0.0 : y;  // no "-0.0"
      Text(image, fmt::format(fmt::runtime(y_format), label), {area.x - 52, p.y + 4}, 0.4);
    }
    for (double x = std::ceil(x0 / xs) * xs; x <= x1 + 1e-9; x += xs) {
      const cv::Point p = Pixel(x, y0);
      cv::line(*image, p, {p.x, p.y + 4}, kBlack);
      Text(image, fmt::format("{:g}", x), {p.x - 8, p.y + 18}, 0.4);
    }
    cv::rectangle(*image, area, kGray);
    Text(image, title, {area.x, area.y - 8}, 0.5);
    Text(image, x_label, {area.br().x - 60, area.br().y + 34}, 0.4);
  }

  void Line(cv::Mat* image, const std::vector<double>& x, const std::vector<double>& y,
            const cv::Scalar& colour, int thickness = 1) const {
    std::vector<cv::Point> points;
    for (size_t i = 0; i < x.size(); ++i) points.push_back(Pixel(x[i], y[i]));
    cv::Mat plot = (*image)(area);
    for (cv::Point& p : points) p -= area.tl();
    cv::polylines(plot, points, false, colour, thickness, cv::LINE_AA);
  }
};

// min and max of `values`, widened to at least `min_range`.
std::pair<double, double> Range(const std::vector<double>& values, double min_range) {
  double lo = values.empty() ? 0 : *std::min_element(values.begin(), values.end());
  double hi = values.empty() ? 1 : *std::max_element(values.begin(), values.end());
  if (hi - lo < min_range) {
    const double mid = 0.5 * (lo + hi);
    lo = mid - 0.5 * min_range, hi = mid + 0.5 * min_range;
  }
  return {lo, hi};
}

double Rmse(const std::vector<double>& d) {
  double sum = 0;
  for (double x : d) sum += x * x;
  return d.empty() ? 0 : std::sqrt(sum / static_cast<double>(d.size()));
}

}  // namespace

cv::Mat RenderRegistrationPicture(const RegistrationTrack& track, const std::string& title,
                                  int width, int height) {
  PERSEUS_REQUIRE(width >= 800 && height >= 400);
  PERSEUS_REQUIRE(track.robot_mm.size() == track.t_s.size() &&
                  track.registered_mm.size() == track.t_s.size() &&
                  (track.corrected_mm.empty() || track.corrected_mm.size() == track.t_s.size()));
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  Text(&image, title, {10, 26}, 0.65, kBlack, 2);
  if (track.t_s.size() < 2) {
    Text(&image, "fewer than two poses overlap the robot log", {10, height / 2}, 0.8);
    return image;
  }
  const bool corrected = !track.corrected_mm.empty();
  const std::vector<Vec3>& placed = corrected ? track.corrected_mm : track.registered_mm;

  // Left: the paths from above, in the plane of the robot path's two largest spreads.
  Vec3 mean;
  const Eigen::Matrix3d axes = PrincipalAxes(track.robot_mm, &mean);
  const Vec3 ax = axes.col(0), ay = axes.col(1);
  auto plane = [&](const Vec3& p) { return Eigen::Vector2d(ax.dot(p - mean), ay.dot(p - mean)); };
  std::vector<double> px, py;
  for (const auto* path : {&track.robot_mm, &track.registered_mm, &placed}) {
    for (const Vec3& p : *path) {
      px.push_back(plane(p).x());
      py.push_back(plane(p).y());
    }
  }
  const int top = 70, bottom = 76;
  const cv::Rect left(70, top, static_cast<int>(0.38 * width) - 70, height - top - bottom);
  auto [x0, x1] = Range(px, 1.0);
  auto [y0, y1] = Range(py, 1.0);
  // One scale for both axes: the wider range decides, the other is centred.
  const double mm_per_px = std::max((x1 - x0) / left.width, (y1 - y0) / left.height) * 1.1;
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  Chart paths{left, cx - 0.5 * mm_per_px * left.width, cx + 0.5 * mm_per_px * left.width,
              cy - 0.5 * mm_per_px * left.height, cy + 0.5 * mm_per_px * left.height};
  paths.Draw(&image, "camera paths from above (mm)", "mm", "{:g}");
  auto draw_path = [&](const std::vector<Vec3>& path, const cv::Scalar& colour, int thickness) {
    std::vector<double> x, y;
    for (const Vec3& p : path) {
      x.push_back(plane(p).x());
      y.push_back(plane(p).y());
    }
    paths.Line(&image, x, y, colour, thickness);
  };
  if (corrected) draw_path(track.registered_mm, kRegistered, 1);
  draw_path(track.robot_mm, kRobot, 3);
  draw_path(placed, kCorrected, 1);
  cv::circle(image,
             paths.Pixel(plane(track.robot_mm.front()).x(), plane(track.robot_mm.front()).y()), 4,
             kRobot, cv::FILLED, cv::LINE_AA);

  // Right, top: each pose's distance to the robot's camera.
  std::vector<double> d_registered, d_placed;
  for (size_t i = 0; i < track.t_s.size(); ++i) {
    d_registered.push_back((track.registered_mm[i] - track.robot_mm[i]).norm());
    d_placed.push_back((placed[i] - track.robot_mm[i]).norm());
  }
  const int right_x = left.br().x + 110, right_w = width - right_x - 30;
  const int chart_h = (height - top - bottom - 70) / 2;
  const double t0 = track.t_s.front(), t1 = std::max(track.t_s.back(), t0 + 1e-3);
  std::vector<double> d_all = d_registered;
  d_all.insert(d_all.end(), d_placed.begin(), d_placed.end());
  const double d_max = std::max(0.1, *std::max_element(d_all.begin(), d_all.end()) * 1.1);
  Chart residual{{right_x, top, right_w, chart_h}, t0, t1, 0, d_max};
  residual.Draw(&image,
                track.smoothing_half_window_s > 0
                    ? fmt::format("distance to the robot's camera (mm; the log smoothed over "
                                  "+-{:g} s)",
                                  track.smoothing_half_window_s)
                    : std::string("distance to the robot's camera (mm)"),
                "time (s)", "{:.2f}");
  if (corrected) residual.Line(&image, track.t_s, d_registered, kRegistered);
  residual.Line(&image, track.t_s, d_placed, kCorrected, 2);

  // Right, bottom: the scale drift.
  const cv::Rect drift_area(right_x, top + chart_h + 70, right_w, chart_h);
  if (!track.knot_t_s.empty()) {
    std::vector<double> pct;
    for (double s : track.knot_scale) pct.push_back(100.0 * (s - 1.0));
    auto [s0, s1] = Range(pct, 2.0);
    Chart drift{drift_area, t0, t1, s0 - 0.1 * (s1 - s0), s1 + 0.1 * (s1 - s0)};
    drift.Draw(&image, "scale drift against the robot (%, relative to the one similarity)",
               "time (s)", "{:+.1f}");
    std::vector<double> kt(track.knot_t_s), kp(pct);
    drift.Line(&image, kt, kp, kCorrected, 2);
    for (size_t k = 0; k < kt.size(); ++k) {
      if (kt[k] >= t0 && kt[k] <= t1) {
        cv::circle(image, drift.Pixel(kt[k], kp[k]), 3, kCorrected, cv::FILLED, cv::LINE_AA);
      }
    }
  } else {
    cv::rectangle(image, drift_area, kGray);
    Text(&image, "no scale drift fitted: one similarity for the whole run",
         {drift_area.x + 10, drift_area.y + drift_area.height / 2});
  }

  // Legend.
  int x = 70;
  const int y = height - 12;
  auto entry = [&](const cv::Scalar& colour, const std::string& label) {
    cv::line(image, {x, y - 5}, {x + 26, y - 5}, colour, 3, cv::LINE_AA);
    Text(&image, label, {x + 32, y});
    x += 40 + static_cast<int>(label.size()) * 8;
  };
  entry(kRobot, "robot-held camera");
  if (corrected) {
    entry(kRegistered, fmt::format("SLAM, one similarity (RMS {:.3f} mm)", Rmse(d_registered)));
    entry(kCorrected, fmt::format("SLAM, scale drift removed (RMS {:.3f} mm)", Rmse(d_placed)));
  } else {
    entry(kCorrected, fmt::format("SLAM, one similarity (RMS {:.3f} mm)", Rmse(d_placed)));
  }
  Text(&image, fmt::format("{} poses within the robot log", track.t_s.size()), {x, y});
  return image;
}

}  // namespace perseus::registration

#include "perseus/mapping/map_picture.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "perseus/util/check.h"

namespace perseus::mapping {

cv::Point2d OrthographicView::Project(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d d = p - centre;
  return {origin_px.x + px_per_unit * right.dot(d), origin_px.y - px_per_unit * up.dot(d)};
}

OrthographicView FitView(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3d& centre,
                         const Eigen::Vector3d& right, const Eigen::Vector3d& up,
                         const cv::Rect& area, double px_per_unit) {
  PERSEUS_REQUIRE(area.width > 0 && area.height > 0);
  OrthographicView view;
  view.centre = centre;
  view.right = right.normalized();
  view.up = up.normalized();
  view.away = view.right.cross(view.up);
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  bool any = false;
  for (const Eigen::Vector3f& point : points) {
    const Eigen::Vector3d d = point.cast<double>() - centre;
    const double x = view.right.dot(d), y = view.up.dot(d);
    if (!any) x0 = x1 = x, y0 = y1 = y;
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    any = true;
  }
  const double w = std::max(x1 - x0, 1e-9), h = std::max(y1 - y0, 1e-9);
  view.px_per_unit = px_per_unit > 0 ? px_per_unit : std::min(area.width / w, area.height / h);
  const double s = view.px_per_unit;
  view.origin_px = {area.x + 0.5 * (area.width - s * w) - s * x0,
                    area.y + 0.5 * (area.height - s * h) + s * y1};
  return view;
}

void SplatPoints(const OrthographicView& view, const std::vector<Eigen::Vector3f>& points,
                 const std::vector<cv::Vec3b>& bgr, const std::vector<bool>& selected, int radius,
                 const cv::Rect& clip, cv::Mat* image, cv::Mat* depth) {
  PERSEUS_REQUIRE(bgr.size() == points.size());
  PERSEUS_REQUIRE(selected.empty() || selected.size() == points.size());
  PERSEUS_REQUIRE(image->type() == CV_8UC3 && depth->type() == CV_32F &&
                  image->size() == depth->size());
  const cv::Rect bounds = clip & cv::Rect(0, 0, image->cols, image->rows);
  for (size_t i = 0; i < points.size(); ++i) {
    if (!selected.empty() && !selected[i]) continue;
    const Eigen::Vector3d p = points[i].cast<double>();
    const cv::Point2d q = view.Project(p);
    const int u = static_cast<int>(std::floor(q.x)), v = static_cast<int>(std::floor(q.y));
    const float z = static_cast<float>(view.Depth(p));
    for (int dv = -radius; dv <= radius; ++dv) {
      for (int du = -radius; du <= radius; ++du) {
        const cv::Point px(u + du, v + dv);
        if (!bounds.contains(px)) continue;
        float& zb = depth->at<float>(px);
        if (z < zb) {
          zb = z;
          image->at<cv::Vec3b>(px) = bgr[i];
        }
      }
    }
  }
}

bool MapPictureOptions::Check() const {
  return width >= 320 && height >= 200 && point_radius_px >= 0 && !unit.empty();
}

namespace {

// 1, 2 or 5 times a power of ten, near `length`.
double RoundLength(double length) {
  const double p = std::pow(10.0, std::floor(std::log10(length)));
  for (double m : {5.0, 2.0, 1.0}) {
    if (m * p <= length) return m * p;
  }
  return p;
}

const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGray(90, 90, 90);

void Text(cv::Mat* image, const std::string& text, cv::Point at, double size, int thickness = 1) {
  cv::putText(*image, text, at, cv::FONT_HERSHEY_SIMPLEX, size, kBlack, thickness, cv::LINE_AA);
}

}  // namespace

cv::Mat RenderMapPicture(const SegmentedMap& map, const std::vector<Eigen::Vector3d>& camera_path,
                         const std::vector<ClassInfo>& classes, const MapPictureOptions& options,
                         const std::string& title) {
  PERSEUS_CHECK(options.Check(), "map picture: invalid options");
  const PointCloud& cloud = map.all;
  cloud.CheckConsistent();
  cv::Mat image(options.height, options.width, CV_8UC3, cv::Scalar(255, 255, 255));
  Text(&image, title, {10, 28}, 0.7, 2);
  if (cloud.empty()) {
    Text(&image, "the map has no points", {10, options.height / 2}, 0.8, 2);
    return image;
  }

  // The two halves of the cloud on either side of the plane of its two largest spreads.
  Eigen::Vector3d mean;
  const Eigen::Matrix3d axes = PrincipalAxes(cloud.points, &mean);
  // The lumen runs left to right the way the camera went.
  const double sign =
      camera_path.size() > 1 && axes.col(0).dot(camera_path.back() - camera_path.front()) < 0 ? -1.0
                                                                                              : 1.0;
  const Eigen::Vector3d along = sign * axes.col(0), across = axes.col(1),
                        normal = along.cross(across);
  std::vector<bool> first_half(cloud.size()), second_half(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    first_half[i] = normal.dot(cloud.points[i].cast<double>() - mean) > 0;
    second_half[i] = !first_half[i];
  }

  // Colours: a target point its class's (red for a label without a class), any other the image's.
  std::array<Color8, 256> class_colour;
  class_colour.fill(Color8(255, 0, 0));
  for (const ClassInfo& k : classes) class_colour[k.label] = k.color;
  std::vector<cv::Vec3b> bgr(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    const uint8_t label = cloud.labels.empty() ? 0 : cloud.labels[i];
    const Color8 c = label > 0              ? class_colour[label]
                     : cloud.colors.empty() ? Color8(170, 170, 170)
                                            : cloud.colors[i];
    bgr[i] = cv::Vec3b(c[2], c[1], c[0]);
  }

  // Panels: the first half seen from the cut (looking along +normal), the second from the other
  // side (along −normal, so `up` flips to keep the picture unmirrored); one scale for both.
  const int top = 64, legend_h = 56, gap = 20;
  const int panel_w = (options.width - 2 * 10 - gap) / 2;
  const cv::Rect area1(10, top, panel_w, options.height - top - legend_h);
  const cv::Rect area2(10 + panel_w + gap, top, panel_w, area1.height);
  // Each panel is fitted to its half and the whole camera path.
  auto half_and_path = [&](const std::vector<bool>& half) {
    std::vector<Eigen::Vector3f> points;
    for (size_t i = 0; i < cloud.size(); ++i) {
      if (half[i]) points.push_back(cloud.points[i]);
    }
    for (const Eigen::Vector3d& c : camera_path) points.push_back(c.cast<float>());
    return points;
  };
  const std::vector<Eigen::Vector3f> fit1 = half_and_path(first_half),
                                     fit2 = half_and_path(second_half);
  const cv::Rect inner1(area1.x + 8, area1.y + 8, area1.width - 16, area1.height - 16);
  const cv::Rect inner2(area2.x + 8, area2.y + 8, area2.width - 16, area2.height - 16);
  OrthographicView view1 = FitView(fit1, mean, along, across, inner1);
  OrthographicView view2 = FitView(fit2, mean, along, -across, inner2);
  const double scale = std::min(view1.px_per_unit, view2.px_per_unit);
  view1 = FitView(fit1, mean, along, across, inner1, scale);
  view2 = FitView(fit2, mean, along, -across, inner2, scale);

  cv::Mat depth(image.size(), CV_32F, cv::Scalar(std::numeric_limits<float>::infinity()));
  SplatPoints(view1, cloud.points, bgr, first_half, options.point_radius_px, area1, &image, &depth);
  SplatPoints(view2, cloud.points, bgr, second_half, options.point_radius_px, area2, &image,
              &depth);
  Text(&image, "one half of the wall, seen from the cut", {area1.x, top - 10}, 0.5);
  Text(&image, "the other half, seen from the cut", {area2.x, top - 10}, 0.5);
  cv::rectangle(image, area1, kGray);
  cv::rectangle(image, area2, kGray);

  // The camera path over both panels, a filled dot where it starts.
  for (const auto& [view, area] : {std::pair{view1, area1}, std::pair{view2, area2}}) {
    if (camera_path.empty()) break;
    cv::Mat panel = image(area);
    std::vector<cv::Point> line;
    for (const Eigen::Vector3d& c : camera_path) {
      const cv::Point2d q = view.Project(c);
      line.emplace_back(static_cast<int>(std::lround(q.x)) - area.x,
                        static_cast<int>(std::lround(q.y)) - area.y);
    }
    cv::polylines(panel, line, false, kBlack, 2, cv::LINE_AA);
    cv::circle(panel, line.front(), 6, kBlack, cv::FILLED, cv::LINE_AA);
  }

  // Legend: scale bar, camera path, classes, counts.
  const int ly = options.height - legend_h / 2 + 6;
  const double bar_units = RoundLength(0.2 * panel_w / scale);
  const int bar_px = static_cast<int>(std::lround(bar_units * scale));
  cv::line(image, {10, ly}, {10 + bar_px, ly}, kBlack, 3);
  cv::line(image, {10, ly - 6}, {10, ly + 6}, kBlack, 2);
  cv::line(image, {10 + bar_px, ly - 6}, {10 + bar_px, ly + 6}, kBlack, 2);
  int x = 20 + bar_px;
  const std::string bar_label = fmt::format("{:g} {}", bar_units, options.unit);
  Text(&image, bar_label, {x, ly + 5}, 0.5);
  x += 30 + 10 * static_cast<int>(bar_label.size());
  cv::line(image, {x, ly}, {x + 30, ly}, kBlack, 2, cv::LINE_AA);
  cv::circle(image, {x, ly}, 5, kBlack, cv::FILLED, cv::LINE_AA);
  Text(&image, "camera path (dot: start)", {x + 40, ly + 5}, 0.5);
  x += 260;
  for (const ClassInfo& k : classes) {
    if (k.label == 0) continue;
    cv::rectangle(image, {x, ly - 8}, {x + 16, ly + 8},
                  cv::Scalar(k.color[2], k.color[1], k.color[0]), cv::FILLED);
    Text(&image, k.name, {x + 22, ly + 5}, 0.5);
    x += 40 + 11 * static_cast<int>(k.name.size());
  }
  Text(&image, fmt::format("{} points, {} target", cloud.size(), map.target.size()),
       {x + 10, ly + 5}, 0.5);
  return image;
}

namespace {

// The tile of a CV_8UC3 image, resized to tile × tile·rows/cols.
cv::Mat Resized(const cv::Mat& image, int tile_w, int tile_h, int interpolation) {
  cv::Mat out;
  cv::resize(image, out, {tile_w, tile_h}, 0, 0, interpolation);
  return out;
}

}  // namespace

cv::Mat RenderKeyframeSheet(const std::vector<KeyframeTile>& tiles,
                            const std::vector<ClassInfo>& classes, const std::string& unit,
                            const std::string& title, int tile_px) {
  PERSEUS_CHECK(tile_px >= 32, "keyframe sheet: tile size {} px is too small", tile_px);
  for (const KeyframeTile& t : tiles) {
    PERSEUS_CHECK(!t.image.empty() && t.image.type() == CV_8UC3,
                  "keyframe sheet: keyframe {}: expected a BGR image", t.frame_index);
    PERSEUS_CHECK(t.labels.empty() || t.labels.type() == CV_8U,
                  "keyframe sheet: keyframe {}: expected an 8-bit label map", t.frame_index);
    PERSEUS_CHECK(t.depth.empty() || t.depth.type() == CV_32F,
                  "keyframe sheet: keyframe {}: expected a float depth map", t.frame_index);
  }
  const int tile_h =
      tiles.empty()
          ? tile_px
          : static_cast<int>(std::lround(tile_px * static_cast<double>(tiles[0].image.rows) /
                                         tiles[0].image.cols));
  const int left = 70, top = 64, gap = 8, bar_w = 90;
  const int width = left + 3 * (tile_px + gap) + bar_w;
  const int height = top + std::max<int>(1, tiles.size()) * (tile_h + gap) + 10;
  cv::Mat sheet(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  Text(&sheet, title, {10, 28}, 0.7, 2);
  if (tiles.empty()) {
    Text(&sheet, "no keyframes", {10, top + tile_h / 2}, 0.8, 2);
    return sheet;
  }
  const char* headers[] = {"frame", "segmentation", "depth after BA"};
  for (int c = 0; c < 3; ++c)
    Text(&sheet, headers[c], {left + c * (tile_px + gap), top - 10}, 0.55);

  // One depth range for the whole sheet, so that rows compare.
  std::vector<float> all;
  for (const KeyframeTile& t : tiles) {
    for (auto it = t.depth.begin<float>(); !t.depth.empty() && it != t.depth.end<float>(); ++it) {
      if (std::isfinite(*it) && *it > 0) all.push_back(*it);
    }
  }
  double near = 1, far = 2;
  if (!all.empty()) {
    std::sort(all.begin(), all.end());
    near = all[all.size() * 2 / 100];
    far = std::max(all[all.size() * 98 / 100], static_cast<float>(near * 1.01 + 1e-9));
  }
  cv::Mat ramp(1, 256, CV_8U);
  for (int i = 0; i < 256; ++i) ramp.at<uint8_t>(0, i) = static_cast<uint8_t>(i);
  cv::Mat turbo;
  cv::applyColorMap(ramp, turbo, cv::COLORMAP_TURBO);
  // Near red, far blue, in log depth: the near wall, where the tissue is, gets the colours.
  auto depth_colour = [&](double d) {
    const double f = std::clamp(std::log(far / d) / std::log(far / near), 0.0, 1.0);
    return turbo.at<cv::Vec3b>(0, static_cast<int>(std::lround(f * 255)));
  };

  for (size_t r = 0; r < tiles.size(); ++r) {
    const KeyframeTile& t = tiles[r];
    const int y = top + static_cast<int>(r) * (tile_h + gap);
    Text(&sheet, fmt::format("{}", t.frame_index), {10, y + tile_h / 2 + 5}, 0.55);
    const cv::Mat image = Resized(t.image, tile_px, tile_h, cv::INTER_AREA);
    image.copyTo(sheet(cv::Rect(left, y, tile_px, tile_h)));

    // Segmentation: class colours at half strength, a class's border in its full colour.
    cv::Mat overlay = image.clone();
    if (!t.labels.empty()) {
      const cv::Mat labels = Resized(t.labels, tile_px, tile_h, cv::INTER_NEAREST);
      for (const ClassInfo& k : classes) {
        if (k.label == 0) continue;
        const cv::Mat in_class = labels == k.label;
        const cv::Vec3b colour(k.color[2], k.color[1], k.color[0]);
        for (int v = 0; v < tile_h; ++v) {
          for (int u = 0; u < tile_px; ++u) {
            if (!in_class.at<uint8_t>(v, u)) continue;
            cv::Vec3b& p = overlay.at<cv::Vec3b>(v, u);
            for (int ch = 0; ch < 3; ++ch) p[ch] = static_cast<uint8_t>((p[ch] + colour[ch]) / 2);
          }
        }
        std::vector<std::vector<cv::Point>> contours;
        cv::findContours(in_class, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
        cv::drawContours(overlay, contours, -1, cv::Scalar(colour[0], colour[1], colour[2]), 2);
      }
    }
    overlay.copyTo(sheet(cv::Rect(left + tile_px + gap, y, tile_px, tile_h)));

    // Depth: black where there is none.
    cv::Mat depth_tile(tile_h, tile_px, CV_8UC3, cv::Scalar(0, 0, 0));
    if (!t.depth.empty()) {
      cv::Mat d;
      cv::resize(t.depth, d, {tile_px, tile_h}, 0, 0, cv::INTER_NEAREST);
      for (int v = 0; v < tile_h; ++v) {
        for (int u = 0; u < tile_px; ++u) {
          const float z = d.at<float>(v, u);
          if (std::isfinite(z) && z > 0) depth_tile.at<cv::Vec3b>(v, u) = depth_colour(z);
        }
      }
    }
    depth_tile.copyTo(sheet(cv::Rect(left + 2 * (tile_px + gap), y, tile_px, tile_h)));
  }

  // The depth colour bar: near at the top.
  const int bx = left + 3 * (tile_px + gap) + 8, by0 = top,
            by1 = std::min(height - 20, top + 2 * tile_h);
  for (int yy = by0; yy <= by1; ++yy) {
    const double d = near * std::pow(far / near, (yy - by0) / std::max(1.0, by1 - by0 + 0.0));
    cv::line(sheet, {bx, yy}, {bx + 20, yy}, depth_colour(d));
  }
  cv::rectangle(sheet, {bx, by0}, {bx + 20, by1}, kBlack);
  for (int k = 0; k <= 4; ++k) {
    const int yy = by0 + k * (by1 - by0) / 4;
    Text(&sheet, fmt::format("{:.3g}", near * std::pow(far / near, k / 4.0)), {bx + 24, yy + 5},
         0.45);
  }
  Text(&sheet, unit, {bx, by0 - 10}, 0.5);
  return sheet;
}

}  // namespace perseus::mapping

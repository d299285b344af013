#include "perseus/eval/heatmap.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "perseus/geometry/principal_axes.h"
#include "perseus/mapping/map_picture.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus::eval {

bool HeatmapOptions::Check() const {
  return max_mm > 0 && width >= 64 && height >= 64 && point_radius_px >= 0;
}

namespace {

// The 256-entry JET lookup table, built once by OpenCV itself.
const cv::Mat& JetTable() {
  static const cv::Mat table = [] {
    cv::Mat ramp(1, 256, CV_8U);
    for (int i = 0; i < 256; ++i) ramp.at<uint8_t>(0, i) = static_cast<uint8_t>(i);
    cv::Mat bgr;
    cv::applyColorMap(ramp, bgr, cv::COLORMAP_JET);
    return bgr;
  }();
  return table;
}

cv::Vec3b JetBgr(double distance_mm, double max_mm) {
  const double f = std::clamp(distance_mm / max_mm, 0.0, 1.0);
  return JetTable().at<cv::Vec3b>(0, static_cast<int>(std::lround(f * 255)));
}

}  // namespace

Color8 DistanceColor(double distance_mm, double max_mm) {
  const cv::Vec3b c = JetBgr(distance_mm, max_mm);
  return Color8(c[2], c[1], c[0]);
}

PointCloud ColorByDistance(const PointCloud& cloud, const std::vector<float>& distances,
                           double max_mm) {
  PERSEUS_REQUIRE(distances.size() == cloud.size());
  PointCloud out = cloud;
  out.colors.resize(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) out.colors[i] = DistanceColor(distances[i], max_mm);
  return out;
}

cv::Mat RenderHeatmap(const PointCloud& colored, const HeatmapOptions& options,
                      const std::string& title) {
  PERSEUS_CHECK(options.Check(), "heat map: invalid options");
  PERSEUS_REQUIRE(colored.colors.size() == colored.size());
  cv::Mat image(options.height, options.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int bar_w = 110;
  const int top = 40;
  const int plot_w = options.width - bar_w - 20, plot_h = options.height - top - 10;
  if (!colored.empty()) {
    // View axes: the two directions of largest spread span the image, the third is depth.
    Eigen::Vector3d mean;
    const Eigen::Matrix3d axes = PrincipalAxes(colored.points, &mean);
    const cv::Rect plot(10, top, plot_w, plot_h);
    const mapping::OrthographicView view =
        mapping::FitView(colored.points, mean, axes.col(0), axes.col(1), plot);
    std::vector<cv::Vec3b> bgr(colored.size());
    for (size_t i = 0; i < colored.size(); ++i) {
      bgr[i] = cv::Vec3b(colored.colors[i][2], colored.colors[i][1], colored.colors[i][0]);
    }
    cv::Mat depth(image.size(), CV_32F, cv::Scalar(std::numeric_limits<float>::max()));
    mapping::SplatPoints(view, colored.points, bgr, {}, options.point_radius_px,
                         cv::Rect(0, 0, image.cols, image.rows), &image, &depth);
  }
  cv::putText(image, title, {10, 28}, cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(0, 0, 0), 2);

  // The colour bar: max at the top, 0 at the bottom, five labels.
  const int bx = options.width - bar_w + 10, by0 = top + 20, by1 = options.height - 30;
  const double max_mm = options.max_mm;
  for (int y = by0; y <= by1; ++y) {
    const double f = static_cast<double>(by1 - y) / (by1 - by0);
    cv::line(image, {bx, y}, {bx + 25, y}, JetBgr(f * max_mm, max_mm));
  }
  cv::rectangle(image, {bx, by0}, {bx + 25, by1}, cv::Scalar(0, 0, 0));
  for (int k = 0; k <= 4; ++k) {
    const int y = by1 - k * (by1 - by0) / 4;
    const std::string label = fmt::format("{:.2g}{}", max_mm * k / 4, k == 4 ? "+" : "");
    cv::putText(image, label, {bx + 30, y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0),
                1);
  }
  cv::putText(image, "mm", {bx, by0 - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1);
  return image;
}

void WritePng(const std::string& path, const cv::Mat& image) {
  WriteFileAtomically(path, [&](const std::string& tmp) {
    std::vector<uchar> buf;
    PERSEUS_CHECK(cv::imencode(".png", image, buf), "{}: PNG encoding failed", path);
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    PERSEUS_CHECK(f != nullptr, "{}: cannot open for writing", path);
    const size_t written = std::fwrite(buf.data(), 1, buf.size(), f);
    const bool ok = std::fclose(f) == 0 && written == buf.size();
    PERSEUS_CHECK(ok, "{}: write failed", path);
  });
}

}  // namespace perseus::eval

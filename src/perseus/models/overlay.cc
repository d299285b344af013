#include "perseus/models/overlay.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "perseus/models/input_blob.h"
#include "perseus/util/check.h"

namespace perseus::models {

cv::Mat ColorizeLabels(const cv::Mat& labels, const std::vector<ModelClass>& classes) {
  PERSEUS_REQUIRE(labels.type() == CV_8UC1, "labels must be CV_8UC1");
  cv::Mat lut(1, 256, CV_8UC3, cv::Scalar(255, 255, 255));
  for (size_t i = 0; i < classes.size() && i < 256; ++i) {
    const auto& c = classes[i].rgb;
    lut.at<cv::Vec3b>(0, static_cast<int>(i)) = cv::Vec3b(c[2], c[1], c[0]);
  }
  cv::Mat labels3, out;
  cv::cvtColor(labels, labels3, cv::COLOR_GRAY2BGR);
  cv::LUT(labels3, lut, out);
  return out;
}

cv::Mat OverlayLabels(const cv::Mat& bgr, const cv::Mat& labels,
                      const std::vector<ModelClass>& classes, double alpha) {
  const cv::Mat image = ToBgr8(bgr, "overlay");
  PERSEUS_REQUIRE(labels.size() == image.size(), "labels and image must have the same size");
  const cv::Mat colour = ColorizeLabels(labels, classes);
  cv::Mat blended;
  cv::addWeighted(image, 1.0 - alpha, colour, alpha, 0.0, blended);
  cv::Mat out = image.clone();
  blended.copyTo(out, labels > 0);
  for (int c = 1; c < static_cast<int>(classes.size()); ++c) {
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(labels == c, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    const auto& rgb = classes[c].rgb;
    cv::drawContours(out, contours, -1, cv::Scalar(rgb[2], rgb[1], rgb[0]), 1, cv::LINE_AA);
  }
  return out;
}

cv::Mat ColorizeDepth(const cv::Mat& depth_mm, const cv::Mat& valid, double min_mm, double max_mm) {
  PERSEUS_REQUIRE(
      depth_mm.type() == CV_32F && valid.type() == CV_8U && depth_mm.size() == valid.size(),
      "depth must be CV_32F with a CV_8U mask of the same size");
  if (min_mm >= max_mm) {
    std::vector<float> v;
    for (int y = 0; y < depth_mm.rows; ++y) {
      for (int x = 0; x < depth_mm.cols; ++x) {
        if (valid.at<uint8_t>(y, x)) v.push_back(depth_mm.at<float>(y, x));
      }
    }
    if (v.empty()) return cv::Mat(depth_mm.size(), CV_8UC3, cv::Scalar(0, 0, 0));
    std::sort(v.begin(), v.end());
    min_mm = v[v.size() * 2 / 100];
    max_mm = std::max(v[v.size() * 98 / 100], static_cast<float>(min_mm) + 1e-3f);
  }
  cv::Mat u8;
  // Near is bright/red: invert so that Turbo's hot end is close to the camera.
  depth_mm.convertTo(u8, CV_8U, -255.0 / (max_mm - min_mm), 255.0 * max_mm / (max_mm - min_mm));
  cv::Mat out;
  cv::applyColorMap(u8, out, cv::COLORMAP_TURBO);
  out.setTo(cv::Scalar(0, 0, 0), valid == 0);
  return out;
}

}  // namespace perseus::models

#include "perseus/models/canonical_view.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "perseus/util/check.h"

namespace perseus::models {

CanonicalView::CanonicalView(const ModelCard& card, cv::Size image_size,
                             const ImageIntrinsics& camera)
    : size_(image_size) {
  if (card.focal_px <= 0 || camera.fx <= 0 || card.input_width <= 0) return;
  PERSEUS_REQUIRE(image_size.width > 0 && image_size.height > 0, "empty image");
  // The training focal in this image's pixels (the network input is the image resized).
  const double canonical_fx = card.focal_px * image_size.width / card.input_width;
  zoom_ = canonical_fx / camera.fx;
  active_ = std::abs(zoom_ - 1.0) > kTolerance;
  // u = zoom (x - c) + centre: the canonical principal point is the image centre.
  const double ccx = 0.5 * (image_size.width - 1);
  const double ccy = 0.5 * (image_size.height - 1);
  image_to_canonical_ =
      cv::Matx23d(zoom_, 0, ccx - zoom_ * camera.cx, 0, zoom_, ccy - zoom_ * camera.cy);
}

cv::Mat CanonicalView::ToCanonical(const cv::Mat& image) const {
  if (!active_) return image;
  PERSEUS_REQUIRE(image.size() == size_, "image is {}x{}, the view was made for {}x{}", image.cols,
                  image.rows, size_.width, size_.height);
  cv::Mat out;
  if (zoom_ < 1.0) {
    // Shrink with area averaging first (no aliasing), then place it with a sub-pixel shift.
    cv::Mat small;
    cv::resize(image, small, cv::Size(), zoom_, zoom_, cv::INTER_AREA);
    const double sx = static_cast<double>(small.cols) / image.cols;
    const double sy = static_cast<double>(small.rows) / image.rows;
    // u = zoom x + t with x = (x_s + 0.5) / s - 0.5 for a pixel x_s of the shrunk image.
    const cv::Matx23d& m = image_to_canonical_;
    const cv::Matx23d a(zoom_ / sx, 0, m(0, 2) + zoom_ * (0.5 / sx - 0.5), 0, zoom_ / sy,
                        m(1, 2) + zoom_ * (0.5 / sy - 0.5));
    cv::warpAffine(small, out, a, size_, cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
  } else {
    cv::warpAffine(image, out, image_to_canonical_, size_, cv::INTER_LINEAR,
                   cv::BORDER_REFLECT_101);
  }
  return out;
}

cv::Mat CanonicalView::FromCanonical(const cv::Mat& map, double fill) const {
  if (!active_) return map;
  PERSEUS_REQUIRE(map.size() == size_, "map is {}x{}, the view was made for {}x{}", map.cols,
                  map.rows, size_.width, size_.height);
  PERSEUS_REQUIRE(map.type() == CV_32F, "map must be CV_32F");
  cv::Mat out;
  // out(x) = map(image_to_canonical · x).
  cv::warpAffine(map, out, image_to_canonical_, size_, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_CONSTANT, cv::Scalar::all(fill));
  return out;
}

}  // namespace perseus::models

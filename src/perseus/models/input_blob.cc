#include "perseus/models/input_blob.h"

#include <opencv2/imgproc.hpp>

#include "perseus/util/check.h"

namespace perseus::models {

int ToCvInterpolation(Interpolation interpolation) {
  switch (interpolation) {
    case Interpolation::kNearest:
      return cv::INTER_NEAREST;
    case Interpolation::kLinear:
      return cv::INTER_LINEAR;
    case Interpolation::kArea:
      return cv::INTER_AREA;
  }
  return cv::INTER_LINEAR;
}

cv::Mat ToBgr8(const cv::Mat& image, const std::string& where) {
  PERSEUS_CHECK(!image.empty(), "{}: empty image", where);
  PERSEUS_CHECK(image.depth() == CV_8U,
                "{}: expected an 8-bit image (CV_8UC3 BGR), found depth {} with {} channels", where,
                image.depth(), image.channels());
  if (image.channels() == 3) return image;
  cv::Mat bgr;
  if (image.channels() == 1) {
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  } else if (image.channels() == 4) {
    cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
  } else {
    PERSEUS_THROW_INPUT("{}: expected 1, 3 or 4 channels, found {}", where, image.channels());
  }
  return bgr;
}

cv::Mat MakeInputBlob(const cv::Mat& image, const ModelCard& card) {
  const cv::Mat bgr = ToBgr8(image, card.path);
  const cv::Size size(card.input_width, card.input_height);
  cv::Mat resized;
  if (bgr.size() == size) {
    resized = bgr;
  } else {
    // INTER_AREA is only an area filter when shrinking; enlarging falls back to linear.
    cv::resize(bgr, resized, size, 0, 0, ToCvInterpolation(card.resize));
  }
  const int shape[] = {1, 3, card.input_height, card.input_width};
  cv::Mat blob(4, shape, CV_32F);
  cv::Mat bgr_planes[3];
  cv::split(resized, bgr_planes);
  for (int c = 0; c < 3; ++c) {
    // Network channel c is image channel 2 - c in RGB order.
    const cv::Mat& src = bgr_planes[card.color_order == ColorOrder::kRgb ? 2 - c : c];
    cv::Mat dst(card.input_height, card.input_width, CV_32F, blob.ptr<float>(0, c));
    const double alpha = card.input_scale / card.std[c];
    const double beta = -card.mean[c] / card.std[c];
    src.convertTo(dst, CV_32F, alpha, beta);
  }
  return blob;
}

}  // namespace perseus::models

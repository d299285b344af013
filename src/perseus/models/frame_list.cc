#include "perseus/models/frame_list.h"

#include <algorithm>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "perseus/io/dataset.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus::models {

namespace fs = std::filesystem;

std::vector<std::string> ListImages(const std::string& dir) {
  PERSEUS_CHECK(fs::is_directory(dir), "image folder: {} does not exist", dir);
  // The listing (extensions, natural order) is the io module's; only the emptiness check is ours.
  std::vector<std::string> files = perseus::ListImages(dir);
  PERSEUS_CHECK(!files.empty(), "image folder: {} has no images (png, jpg, bmp, tif)", dir);
  return files;
}

EndoscopeCircle DetectCircleFromImages(const std::vector<cv::Mat>& images) {
  cv::Mat acc;
  for (const cv::Mat& image : images) {
    if (image.empty()) continue;
    if (acc.empty()) {
      acc = image.clone();
    } else if (image.size() == acc.size() && image.type() == acc.type()) {
      cv::max(acc, image, acc);
    }
  }
  if (acc.empty()) return {};
  return DetectEndoscopeCircle(acc);
}

EndoscopeCircle DetectCircleFromFrames(const std::vector<std::string>& frames, int max_frames) {
  std::vector<cv::Mat> images;
  const size_t n = std::min(frames.size(), static_cast<size_t>(std::max(1, max_frames)));
  for (size_t k = 0; k < n; ++k) {
    images.push_back(cv::imread(frames[k * frames.size() / n], cv::IMREAD_COLOR));
  }
  return DetectCircleFromImages(images);
}

}  // namespace perseus::models

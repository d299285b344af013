#include "perseus/models/frame_list.h"

#include <algorithm>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus::models {

namespace fs = std::filesystem;

std::vector<std::string> ListImages(const std::string& dir) {
  PERSEUS_CHECK(fs::is_directory(dir), "image folder: {} does not exist", dir);
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" ||
        ext == ".tiff") {
      files.push_back(entry.path().string());
    }
  }
  PERSEUS_CHECK(!files.empty(), "image folder: {} has no images (png, jpg, bmp, tif)", dir);
  std::sort(files.begin(), files.end(), NaturalLess);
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

#include "perseus/sim/depth_corruption.h"

#include <algorithm>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "perseus/util/check.h"

namespace perseus::sim {
namespace {

// Gaussian values on a cells × cells grid, bicubic-upsampled to `size`.
cv::Mat SmoothField(int cells, double sigma, cv::Size size, Rng& rng) {
  cv::Mat coarse(cells, cells, CV_32F);
  for (int i = 0; i < cells * cells; ++i)
    coarse.at<float>(i) = static_cast<float>(rng.Normal(0, sigma));
  cv::Mat field;
  cv::resize(coarse, field, size, 0, 0, cv::INTER_CUBIC);
  return field;
}

}  // namespace

cv::Mat CorruptDepth(const cv::Mat& depth_mm, const DepthCorruption& c, Rng& rng) {
  PERSEUS_CHECK(c.Check(), "depth corruption: noise ≥ 0, scale > 0 and holes in [0, 1) expected");
  PERSEUS_CHECK(depth_mm.type() == CV_32F, "depth corruption: expected a CV_32F depth map");
  cv::Mat out =
      depth_mm.mul(1.0f + SmoothField(c.noise_cells, c.noise, depth_mm.size(), rng)) * c.scale;
  out.setTo(0, depth_mm <= 0);
  if (c.holes > 0) {
    const cv::Mat field = SmoothField(c.hole_cells, 1.0, depth_mm.size(), rng);
    const cv::Mat valid = depth_mm > 0;
    std::vector<float> values;
    for (int v = 0; v < field.rows; ++v)
      for (int u = 0; u < field.cols; ++u)
        if (valid.at<uchar>(v, u)) values.push_back(field.at<float>(v, u));
    if (!values.empty()) {
      const size_t k = std::min(values.size() - 1, static_cast<size_t>(c.holes * values.size()));
      std::nth_element(values.begin(), values.begin() + k, values.end());
      out.setTo(0, field < values[k]);
    }
  }
  return out;
}

}  // namespace perseus::sim

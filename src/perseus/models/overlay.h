// Colour pictures of model outputs, for checking a model on a user's video.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "perseus/models/model_card.h"

namespace perseus::models {

// Label map → BGR image in the classes' colours (labels beyond the list are white).
cv::Mat ColorizeLabels(const cv::Mat& labels, const std::vector<ModelClass>& classes);

// The image with non-background labels blended in at `alpha` and class outlines drawn.
cv::Mat OverlayLabels(const cv::Mat& bgr, const cv::Mat& labels,
                      const std::vector<ModelClass>& classes, double alpha = 0.45);

// Depth (mm) → BGR with the Turbo colour map over [min_mm, max_mm] (near = red); invalid pixels
// black. With min_mm >= max_mm the range is taken from the valid pixels (2nd–98th percentile).
cv::Mat ColorizeDepth(const cv::Mat& depth_mm, const cv::Mat& valid, double min_mm = 0,
                      double max_mm = 0);

}  // namespace perseus::models

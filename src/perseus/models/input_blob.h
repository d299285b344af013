// Image → network input, exactly as the card says (and as training/ did when training).
#pragma once

#include <opencv2/core.hpp>

#include "perseus/models/model_card.h"

namespace perseus::models {

// Returns a continuous 4-D CV_32F blob (1, 3, input_height, input_width): the image resized with
// card.resize, channels in card.color_order, x * scale, then (x - mean) / std per channel.
// Accepts CV_8UC3 (BGR), CV_8UC1 and CV_8UC4 (BGRA); throws InputError otherwise.
cv::Mat MakeInputBlob(const cv::Mat& image, const ModelCard& card);

// The image as CV_8UC3 BGR; throws InputError on other types or an empty image.
cv::Mat ToBgr8(const cv::Mat& image, const std::string& where);

int ToCvInterpolation(Interpolation interpolation);

}  // namespace perseus::models

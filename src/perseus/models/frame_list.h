// Helpers shared by `perseus infer` and the training-data tool: listing image frames and finding
// the endoscope circle the way the run-time preprocessing does.
#pragma once

#include <string>
#include <vector>

#include "perseus/camera/preprocessor.h"

namespace perseus::models {

// perseus::ListImages (io/dataset.h), and an InputError if the folder does not exist or has no
// images.
std::vector<std::string> ListImages(const std::string& dir);

// The endoscope circle from the per-pixel maximum of up to `max_frames` frames spread over the
// list (a single dark frame can hide the rim). Invalid circle if none is found.
EndoscopeCircle DetectCircleFromFrames(const std::vector<std::string>& frames, int max_frames = 8);
EndoscopeCircle DetectCircleFromImages(const std::vector<cv::Mat>& images);

}  // namespace perseus::models

// Metric depth: an 8-bit BGR image → depth in millimetres (CV_32F) and a validity mask, in the
// geometry of the input image. NaN, infinite and out-of-range values are never passed on: they
// are set to 0, marked invalid and counted.
//
//   auto depth = models::LoadDepthEstimator("models/perseus_depth.yaml");
//   const models::DepthPrediction d = depth->Estimate(bgr);
#pragma once

#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "perseus/camera/camera_model.h"
#include "perseus/models/canonical_view.h"
#include "perseus/models/frame_ref.h"
#include "perseus/models/model_card.h"

namespace perseus::models {

struct DepthPrediction {
  cv::Mat depth_mm;  // CV_32F, image size; 0 where invalid
  cv::Mat valid;     // CV_8U, 255 valid / 0 invalid
  // Counted at the model's output resolution, before resizing back.
  int num_nonfinite = 0;     // NaN or ±inf values the model produced
  int num_out_of_range = 0;  // finite but outside [min_depth_mm, max_depth_mm]
};

class DepthEstimator {
 public:
  virtual ~DepthEstimator() = default;
  // bgr: CV_8UC3 (CV_8UC1 and CV_8UC4 are converted). `frame` is used only by precomputed
  // results.
  virtual DepthPrediction Estimate(const cv::Mat& bgr, const FrameRef& frame = {}) = 0;
  const ModelCard& card() const { return card_; }
  // The pinhole intrinsics of the images Estimate will be given (e.g. the rectified camera of
  // the preprocessing). With a card that gives input.focal_px and a camera whose focal length
  // differs from it, the prediction's scale comes from the frame resampled to the training focal
  // length, averaged over the frames so far (canonical_view.h). Unset: the model's output as it
  // is. Precomputed results ignore it.
  void SetCamera(const ImageIntrinsics& camera) { camera_ = camera; }

 protected:
  explicit DepthEstimator(ModelCard card) : card_(std::move(card)) {}
  ModelCard card_;
  ImageIntrinsics camera_;
};

std::unique_ptr<DepthEstimator> CreateDepthEstimator(const ModelCard& card,
                                                     const ModelOptions& options = {});
std::unique_ptr<DepthEstimator> LoadDepthEstimator(const std::string& card_path,
                                                   const ModelOptions& options = {});

// SetCamera with a rectified pinhole camera (what perseus run and perseus infer --camera give the
// model), saying in the log when the frames' focal length differs from the model's.
void SetRectifiedCamera(const PinholeCamera& rectified, DepthEstimator* depth);

// Converts a raw depth map (CV_32F, any size; the card's output kind and scale) to millimetres,
// masks and counts NaN/inf/out-of-range values, and resizes back to image_size with
// card.resize_back (linear interpolation uses only valid neighbours).
DepthPrediction DepthFromOutput(const cv::Mat& raw, const ModelCard& card, cv::Size image_size);

}  // namespace perseus::models

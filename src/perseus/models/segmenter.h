// Segmentation: an 8-bit BGR image → a label map (0 = background, 1..K-1 = the card's classes)
// and per-class probabilities, both in the geometry of the input image.
//
//   auto seg = models::LoadSegmenter("models/perseus_seg.yaml");
//   const models::Segmentation s = seg->Segment(bgr);
//   cv::Mat tumour = s.labels == 1;
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "perseus/models/frame_ref.h"
#include "perseus/models/model_card.h"

namespace perseus::models {

struct Segmentation {
  cv::Mat labels;                      // CV_8U, image size
  std::vector<cv::Mat> probabilities;  // one CV_32F per class (index = label), image size
};

class Segmenter {
 public:
  virtual ~Segmenter() = default;
  // bgr: CV_8UC3 (CV_8UC1 and CV_8UC4 are converted). `frame` is used only by precomputed
  // results. Throws InputError on a bad image or a missing precomputed mask.
  virtual Segmentation Segment(const cv::Mat& bgr, const FrameRef& frame = {}) = 0;
  const ModelCard& card() const { return card_; }

 protected:
  explicit Segmenter(ModelCard card) : card_(std::move(card)) {}
  ModelCard card_;
};

// Creates the backend the card names (onnx, torchscript, precomputed) and validates the model
// against the card. The card's task must be segmentation.
std::unique_ptr<Segmenter> CreateSegmenter(const ModelCard& card, const ModelOptions& options = {});
std::unique_ptr<Segmenter> LoadSegmenter(const std::string& card_path,
                                         const ModelOptions& options = {});

// Turns a network output (1, K, h, w) into a Segmentation at image_size: softmax if the card says
// logits, resize back with card.resize_back (linear: probabilities are interpolated, then the
// arg-max is taken; nearest: arg-max at network resolution, then nearest-neighbour).
Segmentation SegmentationFromOutput(const cv::Mat& output, const ModelCard& card,
                                    cv::Size image_size);

}  // namespace perseus::models

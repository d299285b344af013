// Precomputed results, for users who run their models elsewhere: a folder of label masks (8-bit
// PNG, values 0..K-1) or depth maps (16-bit PNG times precomputed.depth_png_scale_mm, or 32-bit
// float TIFF in mm; 0 = no data), one per frame, matched to frames by index (the n-th file in
// natural order is frame n) or by timestamp (the file stem is t_ns; the nearest file within
// precomputed.timestamp_tolerance_ns). A result whose size differs from the frame is resized
// back like a network output.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "perseus/models/depth_estimator.h"
#include "perseus/models/segmenter.h"

namespace perseus::models {

// The files of a precomputed folder and how frames find them.
class PrecomputedIndex {
 public:
  // Lists the files with the given extensions (lower case, with dot) in card.model_path.
  // Throws InputError if the folder is missing or empty, or (timestamp matching) a stem is not
  // an integer.
  PrecomputedIndex(const ModelCard& card, const std::vector<std::string>& extensions);
  // The file for a frame; throws InputError naming the frame when there is none.
  const std::string& Find(const FrameRef& frame) const;
  size_t size() const { return files_.size(); }

 private:
  ModelCard card_;
  std::vector<std::string> files_;
  std::vector<int64_t> t_ns_;  // sorted, parallel to files_ for timestamp matching
};

// The card of a plain folder of such results (no card file beside it), matched by index, in the
// raw frames' geometry (resized back nearest-neighbour). Class names are not known for a folder
// of label maps: label k is "class_k" (background 0), six classes. Throws InputError
// ("<what>: <dir> is neither a model card (.yaml) nor a folder") when `dir` is not a folder.
ModelCard PrecomputedFolderCard(const std::string& dir, Task task, const std::string& what,
                                double depth_png_scale_mm = 0.01);

std::unique_ptr<Segmenter> CreatePrecomputedSegmenter(const ModelCard& card);
std::unique_ptr<DepthEstimator> CreatePrecomputedDepthEstimator(const ModelCard& card);

}  // namespace perseus::models

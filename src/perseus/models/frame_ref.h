// Which frame an image is, for backends that look results up instead of computing them
// (precomputed masks and depth maps are matched by index or by timestamp).
#pragma once

#include <cstdint>
#include <string>

namespace perseus::models {

struct FrameRef {
  int64_t index = -1;  // 0-based position in the sequence; -1 when unknown
  int64_t t_ns = -1;   // timestamp; -1 when unknown
};

// Options shared by every model backend.
struct ModelOptions {
  // Inference threads (OpenCV DNN and LibTorch both default to something else, so it is set).
  int num_threads = 2;
  bool Check() const { return num_threads >= 1; }
};

}  // namespace perseus::models

// The model card: a YAML file next to a model that says how to feed it and how to read its
// output. Every learned model PERSEUS runs (its own demo models and a user's) is described by
// one, so the C++ side never guesses a normalisation or an output unit.
//
//   format: perseus-model-card-1
//   name: perseus-seg-unet16          # free text
//   description: "..."                # optional
//   task: segmentation                # segmentation | depth
//   runtime: onnx                     # onnx (OpenCV DNN) | torchscript (LibTorch) | precomputed
//   model: seg.onnx                   # model file (precomputed: a folder), relative to the card
//   input:
//     width: 128                      # network input size in pixels; the image is resized to it
//     height: 128
//     layout: NCHW                    # the only layout supported
//     color_order: RGB                # RGB | BGR: channel order the network expects
//     scale: 0.00392156862745098      # 8-bit values are multiplied by this first (1/255) ...
//     mean: [0.485, 0.456, 0.406]     # ... then (x - mean[c]) / std[c], c in color_order
//     std: [0.229, 0.224, 0.225]
//     resize: area                    # image → input interpolation: area | linear | nearest
//     focal_px: 56.0                  # depth, optional: the focal length (pixels at the input
//                                     # size) of the rectified camera the model was trained on;
//                                     # for a camera with another one the depth's scale comes
//                                     # from a view resampled to it (canonical_view.h)
//     mirror_average: false           # depth, optional: predict the frame and its left-right
//                                     # mirror image and average the two (in inverse depth);
//                                     # for a model trained with mirrored frames
//   output:
//     kind: logits                    # segmentation: logits | probabilities
//                                     # depth: depth_mm | depth_m | inverse_depth | relative
//     classes:                        # segmentation: one per output channel, label = index
//       - {name: background, color: [0, 0, 0]}   # colour as [R, G, B] for overlays
//       - {name: tumour, color: [255, 64, 64]}
//     scale: 1.0                      # depth: inverse_depth: mm = scale / v; relative:
//     shift: 0.0                      #   mm = scale * v + shift (ignored for depth_mm/depth_m)
//     min_depth_mm: 0.1               # depth outside [min, max] (and NaN/inf) is invalid
//     max_depth_mm: 1000
//     resize_back: linear             # output → image geometry: linear | nearest
//   precomputed:                      # runtime precomputed only
//     match: index                    # index (n-th file in natural order = frame n) | timestamp
//                                     # (file stem = t_ns, nearest within the tolerance)
//     timestamp_tolerance_ns: 1000000
//     depth_png_scale_mm: 0.1         # mm per unit of a 16-bit depth PNG (TIFF is float mm)
//   training: {...}                   # free-form records (data, seeds, figures), not read
//   evaluation: {...}
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace perseus::models {

enum class Task { kSegmentation, kDepth };
enum class Runtime { kOnnx, kTorchScript, kPrecomputed };
enum class ColorOrder { kRgb, kBgr };
enum class Interpolation { kNearest, kLinear, kArea };
enum class OutputKind {
  kLogits,         // segmentation: unnormalised scores, softmax over channels
  kProbabilities,  // segmentation: already in [0, 1] and summing to 1
  kDepthMm,        // depth in millimetres
  kDepthM,         // depth in metres
  kInverseDepth,   // depth_mm = scale / v
  kRelative,       // depth_mm = scale * v + shift
};
enum class MatchBy { kIndex, kTimestamp };

struct ModelClass {
  std::string name;
  std::array<uint8_t, 3> rgb{0, 0, 0};
};

struct ModelCard {
  std::string path;        // the card file itself (for messages)
  std::string model_path;  // absolute or relative to the working directory, resolved from the card
  std::string name;
  std::string description;
  Task task = Task::kSegmentation;
  Runtime runtime = Runtime::kOnnx;

  int input_width = 0;
  int input_height = 0;
  ColorOrder color_order = ColorOrder::kRgb;
  double input_scale = 1.0 / 255.0;
  std::array<double, 3> mean{0.0, 0.0, 0.0};
  std::array<double, 3> std{1.0, 1.0, 1.0};
  Interpolation resize = Interpolation::kArea;
  // Depth models: focal length of the training camera in pixels at the input size; 0 = not
  // given (the output is taken as it is, whatever camera the frames come from).
  double focal_px = 0.0;
  // Depth models: average the prediction of the frame with the mirrored prediction of its
  // left-right mirror image (test-time augmentation; twice the inference time).
  bool mirror_average = false;

  OutputKind output_kind = OutputKind::kLogits;
  std::vector<ModelClass> classes;  // segmentation only
  double depth_scale = 1.0;
  double depth_shift = 0.0;
  double min_depth_mm = 0.1;
  double max_depth_mm = 1000.0;
  Interpolation resize_back = Interpolation::kLinear;

  MatchBy match = MatchBy::kIndex;
  int64_t timestamp_tolerance_ns = 1'000'000;
  double depth_png_scale_mm = 0.1;

  // Number of output channels the network must produce: classes for segmentation, 1 for depth.
  int OutputChannels() const {
    return task == Task::kSegmentation ? static_cast<int>(classes.size()) : 1;
  }
  // Throws InputError naming the card and the field if anything is inconsistent.
  void Validate() const;
};

// Reads and validates a card; the model path is resolved relative to the card's folder. Does
// not open the model (the runtimes do, and check its real shapes against the card).
ModelCard ReadModelCard(const std::string& path);

const char* ToString(Task task);
const char* ToString(Runtime runtime);
const char* ToString(OutputKind kind);

}  // namespace perseus::models

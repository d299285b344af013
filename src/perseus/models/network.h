// One wrapped inference runtime: a network that maps an NCHW float blob (1, 3, H, W) to one NCHW
// float output (1, C, h, w). Loading checks the model against its card (DESIGN: check inputs and
// outputs at load time, not when they first fail): the file exists and parses, every operator
// imports, the declared input shape is the card's, and a dry run on the card's input size gives
// (1, card.OutputChannels(), h, w). Each failure is one InputError naming the card and the model.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "perseus/models/model_card.h"

namespace perseus::models {

struct NetworkOptions {
  // Threads for inference. LibTorch defaults to one thread and OpenCV to all cores, so it is
  // always set explicitly. Both runtimes keep this setting per process (the last model loaded
  // sets it for all).
  int num_threads = 2;
  bool Check() const { return num_threads >= 1; }
};

class Network {
 public:
  virtual ~Network() = default;
  // blob: continuous 4-D CV_32F of input_shape(). Returns a 4-D CV_32F of output_shape().
  virtual cv::Mat Forward(const cv::Mat& blob) = 0;
  // (1, 3, H, W) and (1, C, h, w) as found at load time.
  const std::vector<int>& input_shape() const { return input_shape_; }
  const std::vector<int>& output_shape() const { return output_shape_; }
  virtual const char* runtime_name() const = 0;

 protected:
  std::vector<int> input_shape_;
  std::vector<int> output_shape_;
};

// Loads card.model_path with card.runtime (onnx or torchscript) and validates it (see above).
std::unique_ptr<Network> LoadNetwork(const ModelCard& card, const NetworkOptions& options = {});

// Whether this build has the TorchScript (LibTorch) backend.
bool TorchScriptAvailable();

// Shape as "1x3x128x128" for messages.
std::string ShapeToString(const std::vector<int>& shape);

namespace internal {

// What the ONNX file itself declares (parsed from its protobuf without OpenCV, so that a wrong
// shape is reported as such rather than as whatever the importer trips over).
struct OnnxSignature {
  struct Value {
    std::string name;
    std::vector<int64_t> dims;  // -1 for a dynamic (named or unknown) dimension
  };
  std::vector<Value> inputs;  // graph inputs that are not initializers
  std::vector<Value> outputs;
  std::vector<std::string> op_types;  // distinct, in first-use order
  int64_t opset = -1;                 // default-domain opset
};
// Throws InputError("<path>: corrupt ONNX file ...") if the bytes are not an ONNX model.
OnnxSignature ReadOnnxSignature(const std::string& path);

std::unique_ptr<Network> LoadOnnxNetwork(const ModelCard& card, const NetworkOptions& options);
std::unique_ptr<Network> LoadTorchScriptNetwork(const ModelCard& card,
                                                const NetworkOptions& options);
// Checks a dry-run output shape against the card; `where` names the model.
void CheckOutputShape(const ModelCard& card, const std::vector<int>& shape);

}  // namespace internal
}  // namespace perseus::models

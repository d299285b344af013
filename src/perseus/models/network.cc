#include "perseus/models/network.h"

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus::models {

std::string ShapeToString(const std::vector<int>& shape) {
  std::string s;
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? "x" : "") + std::to_string(shape[i]);
  return s.empty() ? "(scalar)" : s;
}

std::unique_ptr<Network> LoadNetwork(const ModelCard& card, const NetworkOptions& options) {
  PERSEUS_CHECK(options.Check(), "NetworkOptions: num_threads must be >= 1, found {}",
                options.num_threads);
  card.Validate();
  CheckFileExists(card.model_path, fmt::format("{}: field 'model'", card.path));
  switch (card.runtime) {
    case Runtime::kOnnx:
      return internal::LoadOnnxNetwork(card, options);
    case Runtime::kTorchScript:
      return internal::LoadTorchScriptNetwork(card, options);
    case Runtime::kPrecomputed:
      break;
  }
  PERSEUS_THROW_INPUT("{}: runtime 'precomputed' has no network (use CreateSegmenter)", card.path);
}

namespace internal {

void CheckOutputShape(const ModelCard& card, const std::vector<int>& shape) {
  const int channels = card.OutputChannels();
  const bool ok =
      shape.size() == 4 && shape[0] == 1 && shape[1] == channels && shape[2] > 0 && shape[3] > 0;
  if (!ok) {
    PERSEUS_THROW_INPUT(
        "{}: model {} output shape mismatch: the card expects 1x{}xHxW ({} {}), the model gives "
        "{}",
        card.path, card.model_path, channels, channels,
        card.task == Task::kSegmentation ? "classes" : "depth channel", ShapeToString(shape));
  }
}

}  // namespace internal
}  // namespace perseus::models

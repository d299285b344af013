// Stands in for torchscript_network.cc when this build has no LibTorch.
#include "perseus/models/network.h"
#include "perseus/util/check.h"

namespace perseus::models::internal {

std::unique_ptr<Network> LoadTorchScriptNetwork(const ModelCard& card, const NetworkOptions&) {
  PERSEUS_THROW_INPUT(
      "{}: runtime 'torchscript' is not available: this build has no LibTorch (apt-get install "
      "libtorch-dev, then reconfigure with -DPERSEUS_WITH_TORCH=ON), or export the model to ONNX",
      card.path);
}

}  // namespace perseus::models::internal

namespace perseus::models {
bool TorchScriptAvailable() { return false; }
}  // namespace perseus::models

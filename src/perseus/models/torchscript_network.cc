// TorchScript models through LibTorch (built only when CMake found it: PERSEUS_HAVE_TORCH). It
// runs what OpenCV's ONNX importer cannot, e.g. transformer encoders (DepthAnything V2, SAM2).
// LibTorch's headers are heavy and stay inside this file (DESIGN §2).
#include <ATen/Parallel.h>
#include <torch/script.h>
#include <nlohmann/json.hpp>

#include "perseus/models/network.h"
#include "perseus/util/check.h"
#include "perseus/util/logging.h"

namespace perseus::models::internal {
namespace {

// The first line of a c10::Error (the rest is a C++ backtrace).
std::string FirstLine(const char* what) {
  std::string s(what);
  const size_t nl = s.find('\n');
  return nl == std::string::npos ? s : s.substr(0, nl);
}

// A module's output may be a tensor or a tuple/list whose first element is the tensor we want.
at::Tensor FirstTensor(const c10::IValue& v) {
  if (v.isTensor()) return v.toTensor();
  if (v.isTuple() && !v.toTupleRef().elements().empty()) {
    return FirstTensor(v.toTupleRef().elements()[0]);
  }
  if (v.isList() && v.toListRef().size() > 0) return FirstTensor(v.toListRef()[0]);
  throw std::runtime_error("the module returns neither a tensor nor a tuple of tensors");
}

class TorchScriptNetwork : public Network {
 public:
  TorchScriptNetwork(torch::jit::Module module, std::vector<int> in, std::vector<int> out)
      : module_(std::move(module)) {
    input_shape_ = std::move(in);
    output_shape_ = std::move(out);
  }
  cv::Mat Forward(const cv::Mat& blob) override {
    PERSEUS_REQUIRE(blob.dims == 4 && blob.type() == CV_32F && blob.isContinuous() &&
                        std::equal(input_shape_.begin(), input_shape_.end(), blob.size.p),
                    "expected a continuous blob of {}", ShapeToString(input_shape_));
    const c10::InferenceMode guard;
    const std::vector<int64_t> sizes(input_shape_.begin(), input_shape_.end());
    const at::Tensor x =
        torch::from_blob(const_cast<float*>(blob.ptr<float>()), sizes, torch::kFloat32);
    const at::Tensor y = FirstTensor(module_.forward({x})).to(torch::kFloat32).contiguous();
    PERSEUS_CHECK(y.dim() == 4, "TorchScript model output changed rank to {}", y.dim());
    cv::Mat out(static_cast<int>(output_shape_.size()), output_shape_.data(), CV_32F);
    PERSEUS_CHECK(static_cast<size_t>(y.numel()) == out.total(),
                  "TorchScript model output changed size ({} values, expected {})", y.numel(),
                  out.total());
    std::memcpy(out.ptr<float>(), y.data_ptr<float>(), out.total() * sizeof(float));
    return out;
  }
  const char* runtime_name() const override { return "torchscript"; }

 private:
  torch::jit::Module module_;
};

}  // namespace

std::unique_ptr<Network> LoadTorchScriptNetwork(const ModelCard& card,
                                                const NetworkOptions& options) {
  const std::string& model = card.model_path;
  at::set_num_threads(options.num_threads);
  torch::jit::ExtraFilesMap extra{{"perseus_io.json", ""}};
  torch::jit::Module module;
  try {
    module = torch::jit::load(model, torch::kCPU, extra);
  } catch (const c10::Error& e) {
    PERSEUS_THROW_INPUT(
        "{}: model {}: corrupt or unsupported TorchScript file (expected an archive written by "
        "torch.jit.save): {}",
        card.path, model, FirstLine(e.what()));
  } catch (const std::exception& e) {
    PERSEUS_THROW_INPUT("{}: model {}: corrupt TorchScript file: {}", card.path, model,
                        FirstLine(e.what()));
  }
  module.eval();
  const std::vector<int> in_shape = {1, 3, card.input_height, card.input_width};

  // PERSEUS's exporter records the traced shapes; a model without the record is checked by the
  // dry run alone.
  const std::string& io = extra["perseus_io.json"];
  if (!io.empty()) {
    std::vector<int> recorded;
    try {
      recorded = nlohmann::json::parse(io).at("input_shape").get<std::vector<int>>();
    } catch (const std::exception& e) {
      PERSEUS_THROW_INPUT("{}: model {}: unreadable perseus_io.json record: {}", card.path, model,
                          e.what());
    }
    if (recorded != in_shape) {
      PERSEUS_THROW_INPUT(
          "{}: model {} input shape mismatch: the card says {} (NCHW, input.height x "
          "input.width), the model was exported for {}",
          card.path, model, ShapeToString(in_shape), ShapeToString(recorded));
    }
  }

  std::vector<int> out_shape;
  try {
    const c10::InferenceMode guard;
    const std::vector<int64_t> sizes(in_shape.begin(), in_shape.end());
    const at::Tensor y = FirstTensor(module.forward({torch::zeros(sizes)}));
    out_shape.assign(y.sizes().begin(), y.sizes().end());
  } catch (const std::exception& e) {
    PERSEUS_THROW_INPUT("{}: model {} fails to run on a {} input (input shape mismatch?): {}",
                        card.path, model, ShapeToString(in_shape), FirstLine(e.what()));
  }
  CheckOutputShape(card, out_shape);
  PERSEUS_LOG_DEBUG("{}: TorchScript model {} loaded: {} -> {}, {} threads", card.path, model,
                    ShapeToString(in_shape), ShapeToString(out_shape), at::get_num_threads());
  return std::make_unique<TorchScriptNetwork>(std::move(module), in_shape, out_shape);
}

}  // namespace perseus::models::internal

namespace perseus::models {
bool TorchScriptAvailable() { return true; }
}  // namespace perseus::models

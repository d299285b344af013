// ONNX models through OpenCV DNN (always built). OpenCV 4.6's importer knows the usual CNN
// operators but not several that transformer exports use (LayerNormalization, Einsum, GridSample,
// the Identity/Shape chains of nn.MultiheadAttention, ...): those fail at import, and the message
// says so and points at training/README.md for the export settings that work.
#include <algorithm>
#include <fstream>
#include <iterator>
#include <set>
#include <unordered_set>

#include <opencv2/core/utility.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/dnn.hpp>

#include "perseus/models/network.h"
#include "perseus/util/check.h"
#include "perseus/util/logging.h"

namespace perseus::models::internal {
namespace {

// A reader of protobuf's wire format, enough for the few ONNX fields we need.
class ProtoReader {
 public:
  ProtoReader(const uint8_t* begin, const uint8_t* end) : p_(begin), end_(end) {}
  bool Done() const { return p_ >= end_; }

  // Reads the next field key; returns false at the end.
  bool Next(uint32_t* field, uint32_t* wire) {
    if (Done()) return false;
    const uint64_t key = Varint();
    *field = static_cast<uint32_t>(key >> 3);
    *wire = static_cast<uint32_t>(key & 7);
    if (*field == 0) throw std::runtime_error("field number 0");
    return true;
  }
  uint64_t Varint() {
    uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (p_ >= end_) throw std::runtime_error("truncated varint");
      const uint8_t b = *p_++;
      v |= static_cast<uint64_t>(b & 0x7f) << shift;
      if (!(b & 0x80)) return v;
    }
    throw std::runtime_error("varint too long");
  }
  ProtoReader Sub() {
    const uint64_t n = Varint();
    if (n > static_cast<uint64_t>(end_ - p_)) throw std::runtime_error("truncated field");
    ProtoReader sub(p_, p_ + n);
    p_ += n;
    return sub;
  }
  std::string String() {
    ProtoReader s = Sub();
    return std::string(reinterpret_cast<const char*>(s.p_), s.end_ - s.p_);
  }
  void Skip(uint32_t wire) {
    switch (wire) {
      case 0:
        Varint();
        return;
      case 1:
        Advance(8);
        return;
      case 2:
        Sub();
        return;
      case 5:
        Advance(4);
        return;
      default:
        throw std::runtime_error("unsupported wire type " + std::to_string(wire));
    }
  }

 private:
  void Advance(size_t n) {
    if (static_cast<size_t>(end_ - p_) < n) throw std::runtime_error("truncated field");
    p_ += n;
  }
  const uint8_t* p_;
  const uint8_t* end_;
};

// ValueInfoProto { 1: name, 2: TypeProto { 1: Tensor { 2: TensorShapeProto { 1: Dimension {
// 1: dim_value, 2: dim_param } } } } }
OnnxSignature::Value ReadValueInfo(ProtoReader r) {
  OnnxSignature::Value v;
  uint32_t f, w;
  while (r.Next(&f, &w)) {
    if (f == 1 && w == 2) {
      v.name = r.String();
    } else if (f == 2 && w == 2) {
      ProtoReader type = r.Sub();
      while (type.Next(&f, &w)) {
        if (f != 1 || w != 2) {
          type.Skip(w);
          continue;
        }
        ProtoReader tensor = type.Sub();
        while (tensor.Next(&f, &w)) {
          if (f != 2 || w != 2) {
            tensor.Skip(w);
            continue;
          }
          ProtoReader shape = tensor.Sub();
          while (shape.Next(&f, &w)) {
            if (f != 1 || w != 2) {
              shape.Skip(w);
              continue;
            }
            ProtoReader dim = shape.Sub();
            int64_t value = -1;
            while (dim.Next(&f, &w)) {
              if (f == 1 && w == 0) {
                value = static_cast<int64_t>(dim.Varint());
              } else {
                dim.Skip(w);
              }
            }
            v.dims.push_back(value > 0 ? value : -1);
          }
        }
      }
    } else {
      r.Skip(w);
    }
  }
  return v;
}

std::string DimsToString(const std::vector<int64_t>& dims) {
  std::string s;
  for (size_t i = 0; i < dims.size(); ++i) {
    s += (i ? "x" : "") + (dims[i] < 0 ? std::string("?") : std::to_string(dims[i]));
  }
  return s.empty() ? "(no shape)" : s;
}

// Pulls the operator name out of OpenCV's importer message, when it names one.
std::string UnsupportedOpFromMessage(const std::string& msg) {
  for (const char* marker : {"of type \"", "type=\"", "Node ["}) {
    const size_t at = msg.find(marker);
    if (at == std::string::npos) continue;
    const size_t begin = at + std::char_traits<char>::length(marker);
    const size_t end = msg.find_first_of("\"@]", begin);
    if (end != std::string::npos && end > begin) return msg.substr(begin, end - begin);
  }
  return {};
}

// The informative part of an OpenCV exception: its last non-empty line, without the "> "
// continuation marker and the "OpenCV(4.6.0) /path/file.cpp:123: error: (-2:...)" prefix.
std::string LastLine(const std::string& msg) {
  std::string last;
  size_t begin = 0;
  while (begin <= msg.size()) {
    size_t end = msg.find('\n', begin);
    if (end == std::string::npos) end = msg.size();
    std::string line = msg.substr(begin, end - begin);
    while (!line.empty() && (line[0] == '>' || line[0] == ' ')) line.erase(0, 1);
    while (!line.empty() && (line.back() == ' ' || line.back() == '\r')) line.pop_back();
    if (!line.empty()) last = line;
    begin = end + 1;
  }
  const size_t err = last.rfind("error: ");
  if (err != std::string::npos) last = last.substr(err + 7);
  const size_t paren = last.find(") ");
  if (!last.empty() && last[0] == '(' && paren != std::string::npos) last = last.substr(paren + 2);
  return last;
}

// Silences OpenCV's own logging while importing (the error is reported once, by us).
class QuietOpenCvLog {
 public:
  QuietOpenCvLog() : level_(cv::utils::logging::getLogLevel()) {
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  }
  ~QuietOpenCvLog() { cv::utils::logging::setLogLevel(level_); }

 private:
  cv::utils::logging::LogLevel level_;
};

class OnnxNetwork : public Network {
 public:
  OnnxNetwork(cv::dnn::Net net, std::vector<int> in, std::vector<int> out) : net_(std::move(net)) {
    input_shape_ = std::move(in);
    output_shape_ = std::move(out);
  }
  cv::Mat Forward(const cv::Mat& blob) override {
    PERSEUS_REQUIRE(blob.dims == 4 && blob.type() == CV_32F &&
                        std::equal(input_shape_.begin(), input_shape_.end(), blob.size.p),
                    "expected a blob of {}", ShapeToString(input_shape_));
    net_.setInput(blob);
    return net_.forward().clone();
  }
  const char* runtime_name() const override { return "onnx"; }

 private:
  cv::dnn::Net net_;
};

}  // namespace

OnnxSignature ReadOnnxSignature(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  PERSEUS_CHECK(file.good(), "{}: cannot open the ONNX file", path);
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(file)),
                                   std::istreambuf_iterator<char>());
  OnnxSignature sig;
  bool has_graph = false;
  try {
    ProtoReader model(bytes.data(), bytes.data() + bytes.size());
    uint32_t f, w;
    std::vector<OnnxSignature::Value> inputs;
    std::unordered_set<std::string> initializers;
    std::set<std::string> seen_ops;
    while (model.Next(&f, &w)) {
      if (f == 8 && w == 2) {  // opset_import { 1: domain, 2: version }
        ProtoReader op = model.Sub();
        std::string domain;
        int64_t version = -1;
        while (op.Next(&f, &w)) {
          if (f == 1 && w == 2) {
            domain = op.String();
          } else if (f == 2 && w == 0) {
            version = static_cast<int64_t>(op.Varint());
          } else {
            op.Skip(w);
          }
        }
        if (domain.empty() || domain == "ai.onnx") sig.opset = version;
      } else if (f == 7 && w == 2) {  // graph
        has_graph = true;
        ProtoReader graph = model.Sub();
        while (graph.Next(&f, &w)) {
          if (f == 1 && w == 2) {  // node { 4: op_type }
            ProtoReader node = graph.Sub();
            while (node.Next(&f, &w)) {
              if (f == 4 && w == 2) {
                const std::string op = node.String();
                if (seen_ops.insert(op).second) sig.op_types.push_back(op);
              } else {
                node.Skip(w);
              }
            }
          } else if (f == 5 && w == 2) {  // initializer { 8: name }
            ProtoReader tensor = graph.Sub();
            while (tensor.Next(&f, &w)) {
              if (f == 8 && w == 2) {
                initializers.insert(tensor.String());
              } else {
                tensor.Skip(w);
              }
            }
          } else if (f == 11 && w == 2) {
            inputs.push_back(ReadValueInfo(graph.Sub()));
          } else if (f == 12 && w == 2) {
            sig.outputs.push_back(ReadValueInfo(graph.Sub()));
          } else {
            graph.Skip(w);
          }
        }
      } else {
        model.Skip(w);
      }
    }
    for (auto& v : inputs) {
      if (!initializers.count(v.name)) sig.inputs.push_back(std::move(v));
    }
  } catch (const std::runtime_error& e) {
    PERSEUS_THROW_INPUT("{}: corrupt ONNX file: not a valid ONNX protobuf ({})", path, e.what());
  }
  if (!has_graph || sig.inputs.empty() || sig.outputs.empty()) {
    PERSEUS_THROW_INPUT("{}: corrupt ONNX file: no graph with inputs and outputs found", path);
  }
  return sig;
}

std::unique_ptr<Network> LoadOnnxNetwork(const ModelCard& card, const NetworkOptions& options) {
  const std::string& model = card.model_path;
  const OnnxSignature sig = ReadOnnxSignature(model);
  PERSEUS_CHECK(sig.inputs.size() == 1, "{}: model {}: expected one input, found {}", card.path,
                model, sig.inputs.size());
  const std::vector<int64_t> expected_in = {1, 3, card.input_height, card.input_width};
  const std::vector<int64_t>& dims = sig.inputs[0].dims;
  bool in_ok = dims.size() == 4;
  bool dynamic = false;
  for (size_t i = 0; in_ok && i < 4; ++i) {
    if (dims[i] < 0) {
      dynamic = true;
    } else if (dims[i] != expected_in[i]) {
      in_ok = false;
    }
  }
  if (!in_ok) {
    PERSEUS_THROW_INPUT(
        "{}: model {} input shape mismatch: the card says {} (NCHW, input.height x input.width), "
        "the model's input '{}' is {}",
        card.path, model, DimsToString(expected_in), sig.inputs[0].name, DimsToString(dims));
  }
  if (dynamic) {
    PERSEUS_LOG_WARN("{}: model {} has dynamic input dimensions ({}); using the card's {}",
                     card.path, model, DimsToString(dims), DimsToString(expected_in));
  }

  cv::setNumThreads(options.num_threads);
  cv::dnn::Net net;
  try {
    const QuietOpenCvLog quiet;
    net = cv::dnn::readNetFromONNX(model);
  } catch (const cv::Exception& e) {
    const std::string op = UnsupportedOpFromMessage(e.what());
    std::string ops;
    for (const auto& t : sig.op_types) ops += (ops.empty() ? "" : ", ") + t;
    PERSEUS_THROW_INPUT(
        "{}: model {} cannot be imported by OpenCV {} DNN ({}; opset {}; operators used: {}). "
        "Its ONNX importer does not support some transformer operators: export with opset <= 13, "
        "static shapes and CNN operators (training/README.md), or use runtime: torchscript. "
        "OpenCV said: {}",
        card.path, model, CV_VERSION,
        op.empty() ? std::string("an operator or attribute is not supported")
                   : "unsupported operator " + op,
        sig.opset, ops, LastLine(e.what()));
  }
  PERSEUS_CHECK(!net.empty(), "{}: model {}: OpenCV DNN loaded an empty network", card.path, model);
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);

  // Dry run at the card's input size: some unsupported layers only fail here, and the real output
  // shape is only known after it.
  const std::vector<int> in_shape = {1, 3, card.input_height, card.input_width};
  cv::Mat zeros(4, in_shape.data(), CV_32F, cv::Scalar(0));
  cv::Mat out;
  try {
    net.setInput(zeros);
    out = net.forward();
  } catch (const cv::Exception& e) {
    PERSEUS_THROW_INPUT(
        "{}: model {} imports but fails to run on a {} input in OpenCV {} DNN (an unsupported "
        "operator or shape; see training/README.md). OpenCV said: {}",
        card.path, model, ShapeToString(in_shape), CV_VERSION, LastLine(e.what()));
  }
  const std::vector<int> out_shape(out.size.p, out.size.p + out.dims);
  CheckOutputShape(card, out_shape);
  PERSEUS_LOG_DEBUG("{}: ONNX model {} loaded: {} -> {}, opset {}", card.path, model,
                    ShapeToString(in_shape), ShapeToString(out_shape), sig.opset);
  return std::make_unique<OnnxNetwork>(std::move(net), in_shape, out_shape);
}

}  // namespace perseus::models::internal

#include "perseus/models/model_card.h"

#include <cmath>
#include <filesystem>
#include <map>

#include <yaml-cpp/yaml.h>

#include "perseus/io/yaml_file.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus::models {
namespace {

namespace fs = std::filesystem;

// Reads one field with a message naming the card, the field and what was expected.
class CardReader {
 public:
  explicit CardReader(std::string path) : path_(std::move(path)) {}

  YAML::Node Child(const YAML::Node& parent, const std::string& prefix, const std::string& key,
                   bool required) const {
    const YAML::Node node = parent[key];
    if (!node.IsDefined() || node.IsNull()) {
      if (required) PERSEUS_THROW_INPUT("{}: field '{}{}' is missing", path_, prefix, key);
      return YAML::Node();
    }
    return node;
  }

  template <typename T>
  T Get(const YAML::Node& parent, const std::string& prefix, const std::string& key,
        const char* expected, const T* fallback = nullptr) const {
    const YAML::Node node = Child(parent, prefix, key, fallback == nullptr);
    if (!node.IsDefined() || node.IsNull()) return *fallback;
    try {
      return node.as<T>();
    } catch (const YAML::Exception&) {
      PERSEUS_THROW_INPUT("{}: field '{}{}': expected {}, found '{}'", path_, prefix, key, expected,
                          Dump(node));
    }
  }

  template <typename E>
  E Enum(const YAML::Node& parent, const std::string& prefix, const std::string& key,
         const std::map<std::string, E>& values, const E* fallback = nullptr) const {
    std::string names;
    for (const auto& [name, value] : values) names += (names.empty() ? "" : " | ") + name;
    const YAML::Node node = Child(parent, prefix, key, fallback == nullptr);
    if (!node.IsDefined() || node.IsNull()) return *fallback;
    const std::string s = Get<std::string>(parent, prefix, key, names.c_str());
    const auto it = values.find(s);
    if (it == values.end()) {
      PERSEUS_THROW_INPUT("{}: field '{}{}': expected one of {}, found '{}'", path_, prefix, key,
                          names, s);
    }
    return it->second;
  }

  std::array<double, 3> Triple(const YAML::Node& parent, const std::string& prefix,
                               const std::string& key) const {
    const YAML::Node node = Child(parent, prefix, key, true);
    if (!node.IsSequence() || node.size() != 3) {
      PERSEUS_THROW_INPUT("{}: field '{}{}': expected a list of 3 numbers, found '{}'", path_,
                          prefix, key, Dump(node));
    }
    std::array<double, 3> v{};
    for (int i = 0; i < 3; ++i) {
      try {
        v[i] = node[i].as<double>();
      } catch (const YAML::Exception&) {
        PERSEUS_THROW_INPUT("{}: field '{}{}[{}]': expected a number, found '{}'", path_, prefix,
                            key, i, Dump(node[i]));
      }
    }
    return v;
  }

  static std::string Dump(const YAML::Node& node) {
    YAML::Emitter out;
    out << YAML::Flow << node;
    return out.c_str();
  }

 private:
  std::string path_;
};

const std::map<std::string, Interpolation> kInterpolations = {{"nearest", Interpolation::kNearest},
                                                              {"linear", Interpolation::kLinear},
                                                              {"area", Interpolation::kArea}};

}  // namespace

const char* ToString(Task task) { return task == Task::kSegmentation ? "segmentation" : "depth"; }

const char* ToString(Runtime runtime) {
  switch (runtime) {
    case Runtime::kOnnx:
      return "onnx";
    case Runtime::kTorchScript:
      return "torchscript";
    case Runtime::kPrecomputed:
      return "precomputed";
  }
  return "?";
}

const char* ToString(OutputKind kind) {
  switch (kind) {
    case OutputKind::kLogits:
      return "logits";
    case OutputKind::kProbabilities:
      return "probabilities";
    case OutputKind::kDepthMm:
      return "depth_mm";
    case OutputKind::kDepthM:
      return "depth_m";
    case OutputKind::kInverseDepth:
      return "inverse_depth";
    case OutputKind::kRelative:
      return "relative";
  }
  return "?";
}

void ModelCard::Validate() const {
  const std::string& p = path;
  if (runtime != Runtime::kPrecomputed) {
    PERSEUS_CHECK(input_width > 0 && input_height > 0,
                  "{}: field 'input.width/height': expected positive sizes, found {} x {}", p,
                  input_width, input_height);
    for (int c = 0; c < 3; ++c) {
      PERSEUS_CHECK(std::isfinite(mean[c]), "{}: field 'input.mean[{}]': expected a finite number",
                    p, c);
      PERSEUS_CHECK(std::isfinite(std[c]) && std[c] > 0,
                    "{}: field 'input.std[{}]': expected a positive number, found {}", p, c,
                    std[c]);
    }
    PERSEUS_CHECK(std::isfinite(input_scale) && input_scale > 0,
                  "{}: field 'input.scale': expected a positive number, found {}", p, input_scale);
    PERSEUS_CHECK(std::isfinite(focal_px) && focal_px >= 0,
                  "{}: field 'input.focal_px': expected a positive number, found {}", p, focal_px);
    PERSEUS_CHECK(focal_px == 0 || task == Task::kDepth,
                  "{}: field 'input.focal_px': only depth models use it", p);
    PERSEUS_CHECK(!mirror_average || task == Task::kDepth,
                  "{}: field 'input.mirror_average': only depth models use it", p);
  }
  const bool seg_kind =
      output_kind == OutputKind::kLogits || output_kind == OutputKind::kProbabilities;
  if (task == Task::kSegmentation) {
    PERSEUS_CHECK(seg_kind || runtime == Runtime::kPrecomputed,
                  "{}: field 'output.kind': a segmentation model gives logits or probabilities, "
                  "found {}",
                  p, ToString(output_kind));
    PERSEUS_CHECK(
        classes.size() >= 2 && classes.size() <= 255,
        "{}: field 'output.classes': expected 2..255 classes (background first), found {}", p,
        classes.size());
  } else {
    PERSEUS_CHECK(!seg_kind || runtime == Runtime::kPrecomputed,
                  "{}: field 'output.kind': a depth model gives depth_mm, depth_m, inverse_depth "
                  "or relative, found {}",
                  p, ToString(output_kind));
    PERSEUS_CHECK(std::isfinite(depth_scale) && depth_scale != 0.0,
                  "{}: field 'output.scale': expected a non-zero number, found {}", p, depth_scale);
    PERSEUS_CHECK(min_depth_mm >= 0 && max_depth_mm > min_depth_mm,
                  "{}: fields 'output.min_depth_mm/max_depth_mm': expected 0 <= min < max, found "
                  "{} and {}",
                  p, min_depth_mm, max_depth_mm);
  }
  if (runtime == Runtime::kPrecomputed) {
    PERSEUS_CHECK(timestamp_tolerance_ns >= 0,
                  "{}: field 'precomputed.timestamp_tolerance_ns': expected >= 0", p);
    PERSEUS_CHECK(depth_png_scale_mm > 0,
                  "{}: field 'precomputed.depth_png_scale_mm': expected > 0, found {}", p,
                  depth_png_scale_mm);
  }
}

ModelCard ReadModelCard(const std::string& path) {
  const YAML::Node root = LoadYamlFile(path, "model card");
  PERSEUS_CHECK(root.IsMap(), "{}: expected a YAML map (a model card), found something else", path);
  const CardReader r(path);
  ModelCard card;
  card.path = path;
  const std::string format = r.Get<std::string>(root, "", "format", "a string");
  PERSEUS_CHECK(format == "perseus-model-card-1",
                "{}: field 'format': expected 'perseus-model-card-1', found '{}'", path, format);
  const std::string empty;
  card.name = r.Get<std::string>(root, "", "name", "a string");
  card.description = r.Get<std::string>(root, "", "description", "a string", &empty);
  card.task = r.Enum<Task>(root, "", "task",
                           {{"segmentation", Task::kSegmentation}, {"depth", Task::kDepth}});
  card.runtime = r.Enum<Runtime>(root, "", "runtime",
                                 {{"onnx", Runtime::kOnnx},
                                  {"torchscript", Runtime::kTorchScript},
                                  {"precomputed", Runtime::kPrecomputed}});
  const std::string model = r.Get<std::string>(root, "", "model", "a file name");
  const fs::path model_path(model);
  card.model_path = model_path.is_absolute()
                        ? model
                        : (fs::path(path).parent_path() / model_path).lexically_normal().string();

  if (card.runtime != Runtime::kPrecomputed) {
    const YAML::Node in = r.Child(root, "", "input", true);
    card.input_width = r.Get<int>(in, "input.", "width", "a positive integer");
    card.input_height = r.Get<int>(in, "input.", "height", "a positive integer");
    const std::string layout = r.Get<std::string>(in, "input.", "layout", "NCHW");
    PERSEUS_CHECK(layout == "NCHW", "{}: field 'input.layout': expected NCHW, found '{}'", path,
                  layout);
    card.color_order = r.Enum<ColorOrder>(in, "input.", "color_order",
                                          {{"RGB", ColorOrder::kRgb}, {"BGR", ColorOrder::kBgr}});
    const double default_scale = 1.0 / 255.0;
    card.input_scale = r.Get<double>(in, "input.", "scale", "a number", &default_scale);
    card.mean = r.Triple(in, "input.", "mean");
    card.std = r.Triple(in, "input.", "std");
    const Interpolation area = Interpolation::kArea;
    card.resize = r.Enum<Interpolation>(in, "input.", "resize", kInterpolations, &area);
    const double no_focal = 0.0;
    card.focal_px = r.Get<double>(in, "input.", "focal_px", "a positive number", &no_focal);
    const bool no_mirror = false;
    card.mirror_average = r.Get<bool>(in, "input.", "mirror_average", "true or false", &no_mirror);
  }

  const YAML::Node out = r.Child(root, "", "output", true);
  if (card.task == Task::kSegmentation) {
    const OutputKind probabilities = OutputKind::kProbabilities;
    card.output_kind = r.Enum<OutputKind>(
        out, "output.", "kind",
        {{"logits", OutputKind::kLogits}, {"probabilities", OutputKind::kProbabilities}},
        card.runtime == Runtime::kPrecomputed ? &probabilities : nullptr);
    const YAML::Node classes = r.Child(out, "output.", "classes", true);
    PERSEUS_CHECK(classes.IsSequence(), "{}: field 'output.classes': expected a list", path);
    for (size_t i = 0; i < classes.size(); ++i) {
      const std::string prefix = fmt::format("output.classes[{}].", i);
      ModelClass c;
      c.name = r.Get<std::string>(classes[i], prefix, "name", "a string");
      const std::array<double, 3> rgb = r.Triple(classes[i], prefix, "color");
      for (int k = 0; k < 3; ++k) {
        PERSEUS_CHECK(rgb[k] >= 0 && rgb[k] <= 255,
                      "{}: field '{}color': expected values in 0..255, found {}", path, prefix,
                      rgb[k]);
        c.rgb[k] = static_cast<uint8_t>(std::lround(rgb[k]));
      }
      card.classes.push_back(c);
    }
  } else {
    const OutputKind mm = OutputKind::kDepthMm;
    card.output_kind = r.Enum<OutputKind>(out, "output.", "kind",
                                          {{"depth_mm", OutputKind::kDepthMm},
                                           {"depth_m", OutputKind::kDepthM},
                                           {"inverse_depth", OutputKind::kInverseDepth},
                                           {"relative", OutputKind::kRelative}},
                                          card.runtime == Runtime::kPrecomputed ? &mm : nullptr);
    const double one = 1.0, zero = 0.0, min_mm = 0.1, max_mm = 1000.0;
    card.depth_scale = r.Get<double>(out, "output.", "scale", "a number", &one);
    card.depth_shift = r.Get<double>(out, "output.", "shift", "a number", &zero);
    card.min_depth_mm = r.Get<double>(out, "output.", "min_depth_mm", "a number", &min_mm);
    card.max_depth_mm = r.Get<double>(out, "output.", "max_depth_mm", "a number", &max_mm);
  }
  const Interpolation linear = Interpolation::kLinear;
  card.resize_back = r.Enum<Interpolation>(
      out, "output.", "resize_back",
      {{"nearest", Interpolation::kNearest}, {"linear", Interpolation::kLinear}}, &linear);

  if (card.runtime == Runtime::kPrecomputed) {
    const YAML::Node pre = root["precomputed"];
    if (pre && pre.IsMap()) {
      const MatchBy index = MatchBy::kIndex;
      card.match =
          r.Enum<MatchBy>(pre, "precomputed.", "match",
                          {{"index", MatchBy::kIndex}, {"timestamp", MatchBy::kTimestamp}}, &index);
      const int64_t tol = card.timestamp_tolerance_ns;
      card.timestamp_tolerance_ns =
          r.Get<int64_t>(pre, "precomputed.", "timestamp_tolerance_ns", "an integer", &tol);
      const double scale = card.depth_png_scale_mm;
      card.depth_png_scale_mm =
          r.Get<double>(pre, "precomputed.", "depth_png_scale_mm", "a number", &scale);
    }
  }
  card.Validate();
  return card;
}

}  // namespace perseus::models

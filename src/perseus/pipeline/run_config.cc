#include "perseus/pipeline/run_config.h"

#include <algorithm>
#include <cstdint>
#include <functional>
#include <sstream>
#include <type_traits>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <yaml-cpp/yaml.h>

#include "perseus/io/yaml_file.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus::pipeline {
namespace {

// One key of the file: where it is, what it means, how it is read into the options and written
// from them (a YAML scalar; empty: unset, written as a comment).
struct Key {
  std::string section;
  std::string name;
  std::string doc;
  std::function<void(const YAML::Node&, PipelineOptions&)> read;
  std::function<std::string(const PipelineOptions&)> write;
};

// A scalar as YAML reads it back to the same value (a double always with a decimal point or an
// exponent, so that it reads as a float in any YAML reader).
template <typename T>
std::string Scalar(const T& v) {
  if constexpr (std::is_same_v<T, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_integral_v<T>) {
    return std::to_string(v);
  } else {
    std::string s = fmt::format("{}", v);
    if (s.find_first_of(".en") == std::string::npos) s += ".0";
    return s;
  }
}

// A key that is one field of the options; `get` returns the field of the options it is given,
// const or not (`[](auto& o) -> auto& { return o.slam.window; }`).
template <typename Get>
Key Field(std::string section, std::string name, std::string doc, Get get) {
  Key k{std::move(section), std::move(name), std::move(doc), nullptr, nullptr};
  k.read = [get](const YAML::Node& n, PipelineOptions& o) {
    auto& field = get(o);
    field = n.as<std::remove_reference_t<decltype(field)>>();
  };
  k.write = [get](const PipelineOptions& o) { return Scalar(get(o)); };
  return k;
}

// Every key, in the order FormatRunConfig writes them. A reader's own errors (a value of the
// right type but not one of those allowed) name the key; ApplyRunConfig adds the file.
std::vector<Key> MakeKeys() {
  std::vector<Key> keys;
  auto add = [&](Key k) { keys.push_back(std::move(k)); };

  // run
  add({"run", "mode",
       "rgb (monocular) or rgbd (the depth prior inside BA). For perseus run, --depth implies "
       "rgbd unless --mode is given; perseus bench runs the modes of its --modes.",
       [](const YAML::Node& n, PipelineOptions& o) {
         const std::string m = n.as<std::string>();
         PERSEUS_CHECK(m == "rgb" || m == "rgbd", "run.mode: expected rgb or rgbd, found '{}'", m);
         o.mode = m == "rgb" ? SlamMode::kRgb : SlamMode::kRgbd;
       },
       [](const PipelineOptions& o) {
         return std::string(o.mode == SlamMode::kRgb ? "rgb" : "rgbd");
       }});
  add({"run", "depth_kind",
       "What the depth prior is: model (a learned model's prediction: its scale flickers from "
       "frame to frame) or measured (a depth sensor, stereo, a simulator's depth: one scale, the "
       "right shape). Unset: model for a model card, measured for a folder of depth maps.",
       [](const YAML::Node& n, PipelineOptions& o) {
         o.depth_kind = ParseDepthKind(n.as<std::string>(), "run.depth_kind");
       },
       [](const PipelineOptions& o) {
         if (!o.depth_kind) return std::string();
         return std::string(*o.depth_kind == slam::DepthPriorKind::kModel ? "model" : "measured");
       }});
  add(Field(
      "run", "threaded",
      "Capture and preprocessing in one thread, SLAM and the models in another (live "
      "input); the map is the same as the sequential run's.",
      [](auto& o) -> auto& { return o.threaded; }));
  add(Field(
      "run", "every", "Use every N-th frame of the source.",
      [](auto& o) -> auto& { return o.source.every; }));
  add(Field(
      "run", "max_frames", "Stop after this many frames (-1: the whole source).",
      [](auto& o) -> auto& { return o.source.max_frames; }));
  add(Field(
      "run", "model_threads", "Threads of the segmentation and depth models.",
      [](auto& o) -> auto& { return o.model_threads; }));

  // preprocess
  add({"preprocess", "size",
       "Width and height of the rectified frames SLAM and the models see (pixels, a multiple of "
       "8).",
       [](const YAML::Node& n, PipelineOptions& o) {
         o.preprocess.output_width = o.preprocess.output_height = n.as<int>();
       },
       [](const PipelineOptions& o) { return Scalar(o.preprocess.output_width); }});
  add(Field(
      "preprocess", "balance",
      "Field of view of the rectified frames: 0 the largest centred rectangle with no black "
      "corners, 1 the smallest that holds every valid raw pixel. The demo models were "
      "trained at 0.",
      [](auto& o) -> auto& { return o.preprocess.balance; }));
  add(Field(
      "preprocess", "crop_margin",
      "Share of the endoscope circle's radius left out at its rim (dim and blurred).",
      [](auto& o) -> auto& { return o.preprocess.crop_margin; }));

  // slam
  add(Field(
      "slam", "stride", "Input pixels per depth-grid cell (8: a 48×48 grid at 384×384).",
      [](auto& o) -> auto& { return o.slam.stride; }));
  add(Field(
      "slam", "window", "Keyframes the frontend optimises.",
      [](auto& o) -> auto& { return o.slam.window; }));
  add(Field(
      "slam", "motion_threshold",
      "A frame becomes a keyframe when its mean flow from the last keyframe exceeds this "
      "(grid cells).",
      [](auto& o) -> auto& { return o.slam.motion_threshold; }));
  add(Field(
      "slam", "global_ba", "Run the global bundle adjustment at the end.",
      [](auto& o) -> auto& { return o.slam.global_ba; }));
  add(Field(
      "slam", "prior_weight", "RGB-D: the depth prior's weight inside BA.",
      [](auto& o) -> auto& { return o.slam.prior_weight; }));
  add(Field(
      "slam", "prior_relative_exponent",
      "RGB-D: how the prior's weight varies with depth (0: one weight; 2: pixels beyond the "
      "keyframe's median depth held to a relative error).",
      [](auto& o) -> auto& { return o.slam.prior_relative_exponent; }));
  add(Field(
      "slam", "prior_scale_freedom",
      "RGB-D, model prior: how far each keyframe's prior may be rescaled towards its BA "
      "depth (0: as given, 1: free).",
      [](auto& o) -> auto& { return o.slam.prior_scale_freedom; }));
  add(Field(
      "slam", "prior_fusion_neighbours",
      "RGB-D: each keyframe's prior fused with those of this many keyframes before and "
      "after it, before each global BA (0: off).",
      [](auto& o) -> auto& { return o.slam.prior_fusion_neighbours; }));
  add(Field(
      "slam", "prior_fusion_in_frontend", "RGB-D: the prior fusion in the frontend too.",
      [](auto& o) -> auto& { return o.slam.prior_fusion_in_frontend; }));
  add(Field(
      "slam", "prior_fusion_fills_holes",
      "RGB-D: the fusion gives a cell without a prior of its own what two or more "
      "neighbours' priors say there.",
      [](auto& o) -> auto& { return o.slam.prior_fusion_fills_holes; }));
  add(Field(
      "slam", "measured_photometric_in_frontend",
      "Measured prior: the photometric term in the frontend's BA as well as the global "
      "BA's.",
      [](auto& o) -> auto& { return o.slam.measured_prior.photometric_in_frontend; }));
  add(Field(
      "slam", "measured_dark_level",
      "Measured prior: the photometric term skips pixels near one darker than this gray "
      "level (the unlit lumen's edge).",
      [](auto& o) -> auto& { return o.slam.measured_prior.dark_level; }));
  add(Field(
      "slam", "measured_prior_scale_freedom",
      "Measured prior: as prior_scale_freedom (0: one scale for the whole run).",
      [](auto& o) -> auto& { return o.slam.measured_prior.prior_scale_freedom; }));
  add(Field(
      "slam", "keyframe_confidence",
      "A frame also becomes a keyframe when its confident share against the last keyframe "
      "falls below this.",
      [](auto& o) -> auto& { return o.slam.keyframe_confidence; }));
  add(Field(
      "slam", "min_confident_fraction",
      "A new keyframe with fewer confident correspondences than this share of the grid is "
      "rejected and its frame reported lost.",
      [](auto& o) -> auto& { return o.slam.min_confident_fraction; }));
  add(Field(
      "slam", "photometric_weight",
      "Weight of the dense photometric term in BA (0: flow correspondences only).",
      [](auto& o) -> auto& { return o.slam.photometric_weight; }));
  add(Field(
      "slam", "photometric_in_frontend",
      "RGB-D: the photometric term in the frontend's BA as well as the global BA's.",
      [](auto& o) -> auto& { return o.slam.photometric_in_frontend; }));
  add(Field(
      "slam", "photometric_in_frontend_rgb",
      "RGB: the photometric term in the frontend's BA as well as the global BA's.",
      [](auto& o) -> auto& { return o.slam.photometric_in_frontend_rgb; }));
  add(Field(
      "slam", "photometric_dark_level_rgb",
      "RGB: the photometric term skips pixels near one darker than this gray level.",
      [](auto& o) -> auto& { return o.slam.photometric_dark_level_rgb; }));
  add(Field(
      "slam", "proximity_distance",
      "Frontend: keyframes closer than this (grid cells of flow) get proximity edges.",
      [](auto& o) -> auto& { return o.slam.proximity_distance; }));
  add(Field(
      "slam", "max_new_edge_pairs", "Frontend: proximity edge pairs per new keyframe.",
      [](auto& o) -> auto& { return o.slam.max_new_edge_pairs; }));
  add(Field(
      "slam", "updates_per_keyframe",
      "Frontend: updates (new correspondences and BA) per new keyframe.",
      [](auto& o) -> auto& { return o.slam.updates_per_keyframe; }));
  add(Field(
      "slam", "backend_proximity_distance",
      "Global BA: keyframes closer than this (grid cells of flow) get edges.",
      [](auto& o) -> auto& { return o.slam.backend_proximity_distance; }));
  add(Field(
      "slam", "backend_edges_per_keyframe", "Global BA: at most this many edges per keyframe.",
      [](auto& o) -> auto& { return o.slam.backend_edges_per_keyframe; }));
  add(Field(
      "slam", "backend_suppression_radius",
      "Global BA: no two proximity edges of a keyframe this close in index.",
      [](auto& o) -> auto& { return o.slam.backend_suppression_radius; }));
  add(Field(
      "slam", "backend_rounds", "Global BA: rounds of new correspondences and BA.",
      [](auto& o) -> auto& { return o.slam.backend_rounds; }));
  add(Field(
      "slam", "backend_ba_iterations", "Global BA: iterations per round.",
      [](auto& o) -> auto& { return o.slam.backend_ba_iterations; }));
  add(Field(
      "slam", "backend_light_falloff_gamma",
      "Global BA: the correspondences undo the light's fall-off with distance at this "
      "display gamma (0: as the frontend).",
      [](auto& o) -> auto& { return o.slam.backend_light_falloff_gamma; }));
  add(Field(
      "slam", "finish_threads",
      "Threads of the global BA's correspondences and the non-keyframe poses (the results "
      "do not depend on it).",
      [](auto& o) -> auto& { return o.slam.finish_threads; }));
  add(Field(
      "slam", "frontend_threads",
      "Threads of the frontend's edge measurements (the results do not depend on it).",
      [](auto& o) -> auto& { return o.slam.frontend_threads; }));
  add(Field(
      "slam", "flow_normalization_sigma",
      "The flow runs on each image divided by its blurred self, this sigma in working "
      "pixels (removes the light's smooth gain; 0: off).",
      [](auto& o) -> auto& { return o.slam.correspondence.flow_normalization_sigma; }));
  add(Field(
      "slam", "light_falloff_gamma",
      "The frontend's correspondences undo the light's fall-off at this display gamma (0: "
      "off).",
      [](auto& o) -> auto& { return o.slam.correspondence.light_falloff_gamma; }));
  add(Field(
      "slam", "cell_mean_correction",
      "RGB-D: a grid cell's target is its centre's prediction plus the mean correction of "
      "its kept pixels.",
      [](auto& o) -> auto& { return o.slam.correspondence.cell_mean_correction; }));
  add(Field(
      "slam", "cell_mean_correction_in_rgb_mode", "RGB: as cell_mean_correction.",
      [](auto& o) -> auto& { return o.slam_in_rgb_mode.cell_mean_correction; }));
  add(Field(
      "slam", "dark_level",
      "RGB-D, model prior: the photometric term skips pixels near one darker than this "
      "gray level (0: off).",
      [](auto& o) -> auto& { return o.slam.correspondence.dark_level; }));
  add(Field(
      "slam", "border_px",
      "RGB-D: flow targets closer than this to the other view's border (working pixels) get "
      "no confidence.",
      [](auto& o) -> auto& { return o.slam.correspondence.border_px; }));
  add(Field(
      "slam", "border_px_in_rgb_mode", "RGB: as border_px.",
      [](auto& o) -> auto& { return o.slam_in_rgb_mode.border_px; }));
  add(Field(
      "slam", "dark_radius",
      "The dark-level tests look this far (working pixels) for a dark pixel.",
      [](auto& o) -> auto& { return o.slam.correspondence.dark_radius; }));

  // map
  add(Field(
      "map", "output_stride",
      "Back-project every N-th pixel of each keyframe in each direction (1: every pixel).",
      [](auto& o) -> auto& { return o.map.output_stride; }));
  add(Field(
      "map", "viewer_points",
      "map.html, the map in 3D in the browser, holds at most this many points (at least "
      "1000; 0: no map.html); larger maps are thinned, the target classes last.",
      [](auto& o) -> auto& { return o.viewer.max_points; }));
  add(Field(
      "map", "num_neighbours",
      "Multi-view filter: the keyframes this many positions before and after are checked.",
      [](auto& o) -> auto& { return o.map.num_neighbours; }));
  add(Field(
      "map", "min_agreeing_views",
      "Multi-view filter: a pixel is kept when at least this many of them agree with its "
      "depth.",
      [](auto& o) -> auto& { return o.map.min_agreeing_views; }));
  add(Field(
      "map", "max_relative_depth_difference",
      "Multi-view filter: a view agrees when it sees the point within this relative depth.",
      [](auto& o) -> auto& { return o.map.max_relative_depth_difference; }));
  add(Field(
      "map", "max_depth_over_median",
      "Pixels deeper than this multiple of their keyframe's median depth are dropped.",
      [](auto& o) -> auto& { return o.map.max_depth_over_median; }));
  add(Field(
      "map", "min_parallax_deg",
      "RGB-D: a pixel is kept only when an agreeing view sees it under at least this "
      "triangulation angle (degrees; 0: off).",
      [](auto& o) -> auto& { return o.map.min_parallax_deg; }));
  add(Field(
      "map", "min_parallax_deg_in_rgb_mode", "RGB: as min_parallax_deg.",
      [](auto& o) -> auto& { return o.map_in_rgb_mode.min_parallax_deg; }));
  add(Field(
      "map", "min_prior_support",
      "RGB-D with fused priors: pixels where less than this share of the neighbours' "
      "priors agreed with the fused one are dropped (0: off).",
      [](auto& o) -> auto& { return o.map.min_prior_support; }));
  add(Field(
      "map", "target_margin_px",
      "Target pixels this close (pixels) to background are labelled background (0: off).",
      [](auto& o) -> auto& { return o.map.target_margin_px; }));
  add(Field(
      "map", "min_kept_neighbours",
      "A kept pixel needs at least this many kept pixels among its 8 neighbours (0: off).",
      [](auto& o) -> auto& { return o.map.min_kept_neighbours; }));
  add(Field(
      "map", "min_keyframe_kept_share",
      "A keyframe keeps its points only when they are at least this share of its output "
      "pixels (0: off).",
      [](auto& o) -> auto& { return o.map.min_keyframe_kept_share; }));
  add(Field(
      "map", "visibility_neighbours",
      "RGB-D: free-space test over the keyframes this many positions before and after (0: "
      "off): a point that a neighbour sees through is dropped.",
      [](auto& o) -> auto& { return o.map.visibility_neighbours; }));
  add(Field(
      "map", "visibility_neighbours_in_rgb_mode", "RGB: as visibility_neighbours.",
      [](auto& o) -> auto& { return o.map_in_rgb_mode.visibility_neighbours; }));
  add(Field(
      "map", "visibility_tolerance",
      "Free-space test: relative depth beyond which a neighbour sees through a point.",
      [](auto& o) -> auto& { return o.map.visibility_tolerance; }));
  add(Field(
      "map", "occlusion_test_depth_over_median",
      "Free-space test: beyond this multiple of the keyframe's median depth, neighbours that "
      "see nearer surface count against a point too (0: off).",
      [](auto& o) -> auto& { return o.map.occlusion_test_depth_over_median; }));

  // registration
  add(Field(
      "registration", "with_scale", "The SLAM-to-robot alignment estimates a scale (false: rigid).",
      [](auto& o) -> auto& { return o.registration.with_scale; }));
  add(Field(
      "registration", "estimate_time_offset",
      "Search the video-to-robot clock offset within ±max_time_offset_ms.",
      [](auto& o) -> auto& { return o.registration.estimate_time_offset; }));
  add({"registration", "max_time_offset_ms", "The clock offset searched (ms, either way).",
       [](const YAML::Node& n, PipelineOptions& o) {
         o.registration.max_time_offset_ns = static_cast<int64_t>(n.as<double>() * 1e6);
       },
       [](const PipelineOptions& o) {
         return Scalar(static_cast<double>(o.registration.max_time_offset_ns) * 1e-6);
       }});
  add(Field(
      "registration", "scale_drift",
      "Remove the scale drift along the trajectory against the robot from the map and the "
      "keyframes (scale_drift.csv).",
      [](auto& o) -> auto& { return o.scale_drift.enabled; }));
  add(Field(
      "registration", "scale_drift_knot_spacing_s",
      "Scale drift: seconds between the knots of the scale along the trajectory.",
      [](auto& o) -> auto& { return o.scale_drift.knot_spacing_s; }));
  add(Field(
      "registration", "scale_drift_change_per_knot",
      "Scale drift: the expected change of the scale from one knot to the next.",
      [](auto& o) -> auto& { return o.scale_drift.max_change_per_knot; }));
  add(Field(
      "registration", "robot_refinement",
      "After the global BA, the robot's camera positions join a second BA as position "
      "priors.",
      [](auto& o) -> auto& { return o.robot_refinement.enabled; }));
  add(Field(
      "registration", "robot_refinement_in_rgb_mode",
      "The refinement with the robot's positions in RGB mode too.",
      [](auto& o) -> auto& { return o.robot_refinement.in_rgb_mode; }));
  add(Field(
      "registration", "robot_refinement_noise_mm",
      "The robot-held camera's position noise per axis and sample (mm).",
      [](auto& o) -> auto& { return o.robot_refinement.robot_noise_mm; }));
  add(Field(
      "registration", "robot_refinement_smoothing_s",
      "Each keyframe's robot position: a line fitted to the log within ± this (s).",
      [](auto& o) -> auto& { return o.robot_refinement.smoothing_half_window_s; }));
  add(Field(
      "registration", "robot_refinement_information",
      "Weight of the robot's positions in the refinement against the flow.",
      [](auto& o) -> auto& { return o.robot_refinement.slam.information_scale; }));
  add(Field(
      "registration", "robot_refinement_rounds",
      "Rounds of new correspondences and BA in the refinement.",
      [](auto& o) -> auto& { return o.robot_refinement.slam.rounds; }));
  add(Field(
      "registration", "robot_refinement_prior_scale_freedom",
      "RGB-D: prior_scale_freedom during the refinement.",
      [](auto& o) -> auto& { return o.robot_refinement.slam.prior_scale_freedom; }));
  return keys;
}

const std::vector<Key>& Keys() {
  static const std::vector<Key> keys = MakeKeys();
  return keys;
}

const std::vector<std::pair<std::string, std::string>>& Sections() {
  static const std::vector<std::pair<std::string, std::string>> sections = {
      {"run", "What runs: the mode, the depth prior's kind, threads, which frames."},
      {"preprocess",
       "The frames SLAM and the models see: the fisheye rectified to a pinhole, cropped to the "
       "endoscope's circle, resized (camera/preprocessor.h)."},
      {"slam",
       "Dense SLAM: keyframes, the frontend, the global BA, the depth prior, the photometric "
       "term and the flow (slam/slam.h, slam/correspondence.h)."},
      {"map",
       "The segmented point cloud: which keyframe pixels become points "
       "(mapping/segmented_map.h)."},
      {"registration",
       "With a robot log: the alignment to the robot, the scale drift along the trajectory and "
       "the second BA with the robot's positions (registration/, pipeline/pipeline.h)."}};
  return sections;
}

// `text` as comment lines of at most 96 columns, each starting with `indent` and "# ".
std::string Comment(const std::string& text, const std::string& indent) {
  std::string out, line;
  std::istringstream words(text);
  for (std::string w; words >> w;) {
    if (!line.empty() && indent.size() + 2 + line.size() + 1 + w.size() > 96) {
      out += indent + "# " + line + "\n";
      line.clear();
    }
    line += (line.empty() ? "" : " ") + w;
  }
  if (!line.empty()) out += indent + "# " + line + "\n";
  return out;
}

}  // namespace

void ApplyRunConfig(const std::string& path, PipelineOptions* o) {
  const YAML::Node root = LoadYamlFile(path, "run configuration");
  if (root.IsNull()) return;  // an empty file (or only comments) changes nothing
  PERSEUS_CHECK(root.IsMap(), "{}: expected a map of sections", path);
  std::vector<std::pair<const Key*, YAML::Node>> given;  // every key the file sets
  std::vector<std::string> section_names;
  for (const auto& s : Sections()) section_names.push_back(s.first);
  for (const auto& kv : root) {
    const std::string name = kv.first.as<std::string>();
    PERSEUS_CHECK(
        std::find(section_names.begin(), section_names.end(), name) != section_names.end(),
        "{}: unknown section '{}' (known: {})", path, name, fmt::join(section_names, ", "));
    const YAML::Node& node = kv.second;
    if (node.IsNull()) continue;  // "slam:" with nothing under it
    PERSEUS_CHECK(node.IsMap(), "{}: '{}' must be a map", path, name);
    for (const auto& entry : node) {
      const std::string key = entry.first.as<std::string>();
      const Key* k = nullptr;
      std::vector<std::string> known_keys;
      for (const Key& candidate : Keys()) {
        if (candidate.section != name) continue;
        if (candidate.name == key) k = &candidate;
        known_keys.push_back(candidate.name);
      }
      PERSEUS_CHECK(k != nullptr, "{}: unknown key '{}.{}' (known: {})", path, name, key,
                    fmt::join(known_keys, ", "));
      try {
        k->read(entry.second, *o);
      } catch (const YAML::Exception&) {
        PERSEUS_THROW_INPUT("{}: '{}.{}' has a value of the wrong type", path, name, key);
      } catch (const InputError& e) {
        PERSEUS_THROW_INPUT("{}: {}", path, e.what());
      }
      given.push_back({k, entry.second});
    }
  }
  // The file's settings over the defaults must make valid options; when they do not, the first
  // key that is invalid on its own is named (the option structs' checks say only which struct).
  auto check = [](const std::vector<std::pair<const Key*, YAML::Node>>& settings) {
    PipelineOptions probe;
    for (const auto& [k, node] : settings) k->read(node, probe);
    probe.ValidateSettings();
  };
  try {
    check(given);
  } catch (const InputError& e) {
    for (const auto& setting : given) {
      try {
        check({setting});
      } catch (const InputError&) {
        PERSEUS_THROW_INPUT("{}: '{}.{}: {}' is out of range", path, setting.first->section,
                            setting.first->name, setting.first->write(*o));
      }
    }
    PERSEUS_THROW_INPUT("{}: these settings together are invalid ({})", path, e.what());
  }
}

std::string FormatRunConfig(const PipelineOptions& options) {
  std::string out =
      "# PERSEUS run configuration: perseus run --config FILE (or perseus bench --config FILE).\n"
      "# Every key with its value; a file may give any subset of them, the rest keep their\n"
      "# defaults, and options on the command line override the file. `perseus config` writes\n"
      "# this (with --config FILE: the defaults with FILE applied).\n";
  for (const auto& [section, doc] : Sections()) {
    out += "\n" + Comment(doc, "") + section + ":\n";
    for (const Key& k : Keys()) {
      if (k.section != section) continue;
      out += Comment(k.doc, "  ");
      const std::string value = k.write(options);
      out += value.empty() ? "  # " + k.name + ":\n" : "  " + k.name + ": " + value + "\n";
    }
  }
  return out;
}

std::vector<std::string> RunConfigKeys() {
  std::vector<std::string> out;
  for (const Key& k : Keys()) out.push_back(k.section + "." + k.name);
  return out;
}

}  // namespace perseus::pipeline

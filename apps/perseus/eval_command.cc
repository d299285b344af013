// perseus eval — metrics of one or several runs against CT ground truth (DESIGN §9): a table in
// the layout of the method's Table 1 (one column per run), JSON with every number and heat maps.
//
//   perseus eval --map map.ply [--target target.ply] --ct ct_surface.ply [--ct-target ct.ply]
//                [--align known:FILE|icp[:FILE]|none] [--trajectory t.tum --gt poses_gt.tum]
//                [--keyframes DIR --masks DIR] [--timing timing.csv] [--out DIR]
//   perseus eval --run A=runs/a --run B=runs/b --ct ct_surface.ply ... --out DIR
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "perseus/eval/evaluate.h"
#include "perseus/eval/placement.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/logging.h"

namespace perseus::cli {
namespace {

struct EvalArgs {
  eval::RunInputs single{};       // from --map etc.
  std::vector<std::string> runs;  // NAME=DIR
  bool gt_masks = false;          // --run folders: precision against gt_masks/
  eval::ReferenceInputs reference;
  std::string align = "auto";
  std::string trajectory_align = "sim3";
  std::string association = "interpolate";
  double max_dt_ms = 20.0;
  std::vector<int> target_labels;
  std::string out_dir;
  eval::EvaluateOptions options;
};

void Run(const EvalArgs& a) {
  eval::EvaluateOptions options = a.options;
  options.out_dir = a.out_dir;
  options.trajectory.with_scale = a.trajectory_align == "sim3";
  options.trajectory.association = a.association == "nearest" ? eval::TimeAssociation::kNearest
                                                              : eval::TimeAssociation::kInterpolate;
  options.trajectory.max_time_difference_ns = static_cast<int64_t>(a.max_dt_ms * 1e6);
  for (int l : a.target_labels) {
    PERSEUS_CHECK(l >= 1 && l <= 255, "--target-labels: expected labels in 1..255, found {}", l);
    options.segmentation.target_labels.push_back(static_cast<uint8_t>(l));
  }

  std::vector<eval::RunInputs> runs;
  for (const std::string& spec : a.runs) {
    const size_t eq = spec.find('=');
    PERSEUS_CHECK(eq != std::string::npos && eq > 0 && eq + 1 < spec.size(),
                  "--run: expected NAME=DIR, found '{}'", spec);
    runs.push_back(eval::RunInputsFromFolder(spec.substr(0, eq), spec.substr(eq + 1)));
    if (a.gt_masks) {
      const std::string gt = spec.substr(eq + 1) + "/gt_masks";
      PERSEUS_CHECK(std::filesystem::is_directory(gt),
                    "--gt-masks: {} does not exist (run with --gt-masks DIR to write it)", gt);
      runs.back().masks_dir = gt;
    }
  }
  if (!a.single.map_path.empty()) {
    eval::RunInputs r = a.single;
    if (r.name.empty())
      r.name = std::filesystem::path(r.map_path).parent_path().filename().string();
    if (r.name.empty()) r.name = "run";
    runs.push_back(r);
  }
  PERSEUS_CHECK(!runs.empty(), "perseus eval: give --map FILE or at least one --run NAME=DIR");

  // --align: none | icp[:FILE] | known[:FILE] | auto (known when a registration file exists).
  std::string mode = a.align, file;
  if (const size_t colon = a.align.find(':'); colon != std::string::npos) {
    mode = a.align.substr(0, colon);
    file = a.align.substr(colon + 1);
    PERSEUS_CHECK(!file.empty(), "--align: expected {}:FILE, found '{}'", mode, a.align);
  }
  PERSEUS_CHECK(
      mode == "none" || mode == "icp" || mode == "known" || mode == "auto" || mode == "trajectory",
      "--align: expected known[:FILE], icp[:FILE], trajectory, none or auto, found '{}'", a.align);
  PERSEUS_CHECK(mode != "trajectory" || file.empty(), "--align trajectory takes no file");
  if (!file.empty()) {
    for (auto& r : runs) r.registration_path = file;
  }

  const eval::Reference reference = eval::LoadReference(a.reference);
  std::vector<eval::RunEvaluation> results;
  for (const auto& r : runs) {
    eval::EvaluateOptions o = options;
    if (mode == "none") {
      o.placement = eval::Placement::kNone;
    } else if (mode == "icp") {
      o.placement = eval::Placement::kIcp;
    } else if (mode == "known") {
      o.placement = eval::Placement::kKnown;
    } else if (mode == "trajectory") {
      o.placement = eval::Placement::kTrajectory;
    } else {
      // auto: a registration into the CT (ct_from_slam / ct_from_map) places the map; the
      // pipeline's base_from_slam does not: its map.ply is already in the robot base frame.
      const bool to_ct = !r.registration_path.empty() &&
                         (eval::YamlHasField(r.registration_path, "ct_from_slam") ||
                          eval::YamlHasField(r.registration_path, "ct_from_map"));
      o.placement = to_ct ? eval::Placement::kKnown : eval::Placement::kNone;
      if (to_ct) {
        PERSEUS_LOG_INFO("{}: placement known from {}", r.name, r.registration_path);
      } else if (!r.registration_path.empty()) {
        PERSEUS_LOG_WARN(
            "{}: {} registers the map to the robot (base_from_slam), not to the CT: no placement "
            "(for a simulated dataset: --align known:DATASET/meta.yaml --registration-field "
            "base_from_ct --invert-registration)",
            r.name, r.registration_path);
      } else {
        PERSEUS_LOG_INFO("{}: placement none (no registration file)", r.name);
      }
    }
    results.push_back(eval::EvaluateRun(r, reference, o));
  }

  const std::string table = eval::FormatTable(results);
  std::printf("%s", table.c_str());
  for (const auto& r : results) {
    for (const auto& w : r.warnings) std::printf("warning: %s: %s\n", r.name.c_str(), w.c_str());
  }
  if (!a.out_dir.empty()) {
    EnsureWritableDirectory(a.out_dir);
    WriteTextFileAtomically(a.out_dir + "/eval.json", eval::FormatJson(results, options));
    WriteTextFileAtomically(a.out_dir + "/table.md", table);
    PERSEUS_LOG_INFO(
        "wrote {}/eval.json, table.md and the heat maps (<run>_heatmap.ply/.png, "
        "JET colour scale 0–{} mm)",
        a.out_dir, options.heatmap.max_mm);
  }
}

}  // namespace

void AddEvalCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "eval",
      "Evaluate runs against CT ground truth (reconstruction, segmentation, trajectory, "
      "timing)");
  auto a = std::make_shared<EvalArgs>();
  cmd->add_option("--run", a->runs,
                  "A run folder as NAME=DIR (map.ply, target.ply, trajectory.tum, "
                  "registration.yaml, timing.csv, keyframes/, masks/); repeat for a side-by-side "
                  "table");
  cmd->add_option("--map", a->single.map_path, "Reconstructed cloud (PLY) of a single run")
      ->check(CLI::ExistingFile);
  cmd->add_option("--name", a->single.name, "Column name of the --map run");
  cmd->add_option("--target", a->single.target_path, "Target cloud (PLY) of the --map run")
      ->check(CLI::ExistingFile);
  cmd->add_option("--trajectory", a->single.trajectory_path, "Estimated trajectory (TUM)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--registration", a->single.registration_path,
                  "Registration YAML of the --map run (ct_from_slam similarity)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--timing", a->single.timing_path, "Per-frame timings (timing.csv)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--keyframes", a->single.keyframes_dir,
                  "Keyframes folder (keyframes.json) for segmentation precision")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--masks", a->single.masks_dir, "Keyframe masks folder (NNNNNN.png)")
      ->check(CLI::ExistingDirectory);
  cmd->add_flag("--gt-masks", a->gt_masks,
                "--run folders: segmentation precision against their gt_masks/ (ground truth, "
                "as the bench scores it) instead of the predicted masks/");
  cmd->add_option("--ct", a->reference.ct_path, "CT surface cloud (PLY, mm)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--ct-target", a->reference.ct_target_path, "CT target cloud (PLY, mm)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--gt", a->reference.gt_trajectory_path, "Ground-truth trajectory (TUM)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--align", a->align,
                  "Placement in the CT frame: known[:FILE] (registration similarity), icp[:FILE] "
                  "(ICP with scale from FILE, the run's registration, or the trajectory alignment "
                  "to --gt, else identity), trajectory (Sim3 of the trajectory onto --gt, which "
                  "must be in the CT frame), none, or "
                  "auto (known if the run's registration.yaml has ct_from_slam or ct_from_map)")
      ->capture_default_str();
  cmd->add_option("--registration-field", a->options.registration_field,
                  "Similarity field in the registration YAML (default: ct_from_slam, "
                  "base_from_slam or ct_from_map)");
  cmd->add_flag("--invert-registration", a->options.invert_registration,
                "Use the inverse of the registration similarity (e.g. --registration-field "
                "base_from_ct of a simulated dataset's meta.yaml for a map in the robot base "
                "frame)");
  cmd->add_option("--icp-max-scale-change", a->options.icp.max_scale_change,
                  "ICP keeps the scale within this factor of its start")
      ->capture_default_str()
      ->check(AtLeast(1));
  cmd->add_flag(
      "--icp-rigid", [a](int64_t) { a->options.icp.with_scale = false; },
      "ICP without scale (for a map that is already metric)");
  cmd->add_option("--icp-max-distance", a->options.icp.max_correspondence_distance,
                  "ICP correspondence distance in mm (must cover the initial error)")
      ->capture_default_str()
      ->check(GreaterThan(0));
  cmd->add_option("--icp-final-distance", a->options.icp.final_correspondence_distance,
                  "ICP final correspondence distance in mm (0: same as max)")
      ->capture_default_str()
      ->check(AtLeast(0));
  cmd->add_option("--coverage-threshold", a->options.surface.coverage_threshold_mm,
                  "A CT point is covered with a reconstructed point within this distance (mm)")
      ->capture_default_str()
      ->check(GreaterThan(0));
  cmd->add_flag("--point-to-plane", a->options.surface.point_to_plane,
                "Distances to the nearest CT point's tangent plane (needs CT normals)");
  cmd->add_option("--trajectory-align", a->trajectory_align, "ATE alignment: sim3 or se3")
      ->check(CLI::IsMember({"sim3", "se3"}))
      ->capture_default_str();
  cmd->add_option("--association", a->association, "Timestamp association")
      ->check(CLI::IsMember({"interpolate", "nearest"}))
      ->capture_default_str();
  cmd->add_option("--max-dt-ms", a->max_dt_ms, "Largest time difference for nearest association")
      ->capture_default_str()
      ->check(AtLeast(0));
  cmd->add_option("--rpe-delta", a->options.trajectory.rpe_delta,
                  "RPE over poses this many pairs apart")
      ->capture_default_str()
      ->check(GreaterThan(0));
  cmd->add_option("--target-labels", a->target_labels,
                  "Mask labels that count as target (default: any non-zero)")
      ->delimiter(',');
  cmd->add_option("--heatmap-max", a->options.heatmap.max_mm,
                  "Distance (mm) shown in the reddest colour of the heat maps")
      ->capture_default_str()
      ->check(GreaterThan(0));
  cmd->add_option("--out", a->out_dir,
                  "Output folder: eval.json, table.md, <run>_heatmap.ply, .png and .html (3D)");
  cmd->callback([a] { Run(*a); });
}

}  // namespace perseus::cli

#include "perseus/eval/evaluate.h"

#include <cctype>
#include <filesystem>
#include <functional>
#include <tuple>

#include <fmt/format.h>
#include <Eigen/SVD>
#include <nlohmann/json.hpp>

#include "perseus/eval/keyframe_views_io.h"
#include "perseus/eval/placement.h"
#include "perseus/io/trajectory_io.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/logging.h"

namespace perseus::eval {

namespace fs = std::filesystem;

bool EvaluateOptions::Check() const {
  return icp.Check() && surface.Check() && segmentation.Check() && trajectory.Check() &&
         heatmap.Check();
}

RunInputs RunInputsFromFolder(const std::string& name, const std::string& dir) {
  PERSEUS_CHECK(fs::is_directory(dir), "run '{}': {} is not a folder", name, dir);
  RunInputs r;
  r.name = name;
  auto opt = [&](const char* file) {
    const fs::path p = fs::path(dir) / file;
    return fs::exists(p) ? p.string() : std::string();
  };
  r.map_path = (fs::path(dir) / "map.ply").string();
  CheckFileExists(r.map_path, fmt::format("run '{}': map", name));
  r.target_path = opt("target.ply");
  r.trajectory_path = opt("trajectory.tum");
  r.registration_path = opt("registration.yaml");
  r.timing_path = opt("timing.csv");
  if (r.timing_path.empty()) r.timing_path = opt("frames.csv");
  r.keyframes_dir = FindKeyframesFolder(dir);
  if (!r.keyframes_dir.empty() && fs::is_directory(fs::path(dir) / "masks")) {
    r.masks_dir = (fs::path(dir) / "masks").string();
  }
  return r;
}

Reference LoadReference(const ReferenceInputs& in) {
  PERSEUS_CHECK(!in.ct_path.empty(), "evaluation: a CT surface cloud is required");
  Reference r;
  r.ct = ReadPly(in.ct_path);
  PERSEUS_CHECK(!r.ct.empty(), "{}: the CT surface cloud has no points", in.ct_path);
  if (!in.ct_target_path.empty()) {
    r.ct_target = ReadPly(in.ct_target_path);
    PERSEUS_CHECK(!r.ct_target->empty(), "{}: the CT target cloud has no points",
                  in.ct_target_path);
  }
  if (!in.gt_trajectory_path.empty()) r.gt_trajectory = ReadTum(in.gt_trajectory_path);
  return r;
}

namespace {

// The keyframes placed in the CT frame as the map is; what they see of the CT (and of its target)
// and how much of that the map covers.
SurfaceInView MeasureSurfaceInView(const std::vector<KeyframeView>& keyframes,
                                   const Sim3& ct_from_map, const Reference& ref,
                                   const std::vector<uint8_t>& ct_covered,
                                   const std::vector<uint8_t>& target_covered,
                                   const SurfaceInViewOptions& options) {
  std::vector<CameraView> views;
  for (const KeyframeView& k : keyframes)
    views.push_back({k.camera, ct_from_map.TransformPose(k.world_from_cam)});
  SurfaceInView out;
  out.keyframes = static_cast<int>(views.size());
  // The share of `ct` in view and the share of that which `covered` flags.
  auto share_and_coverage = [&](const PointCloud& ct, const std::vector<uint8_t>& covered) {
    const std::vector<uint8_t> seen = CtPointsInView(ct, views, options);
    size_t n = 0, both = 0;
    for (size_t i = 0; i < seen.size(); ++i) {
      n += seen[i];
      both += seen[i] & covered[i];
    }
    return std::make_tuple(n, ct.empty() ? 0.0 : static_cast<double>(n) / ct.size(),
                           n == 0 ? 0.0 : static_cast<double>(both) / n);
  };
  std::tie(out.ct_points, out.share, out.coverage) = share_and_coverage(ref.ct, ct_covered);
  if (ref.ct_target && !target_covered.empty())
    std::tie(std::ignore, out.target_share, out.target_coverage) =
        share_and_coverage(*ref.ct_target, target_covered);
  return out;
}

}  // namespace

RunEvaluation EvaluateRun(const RunInputs& run, const Reference& ref,
                          const EvaluateOptions& options) {
  PERSEUS_CHECK(options.Check(), "evaluation: invalid options");
  RunEvaluation ev;
  ev.name = run.name;
  const std::string label = run.name.empty() ? std::string("run") : "run '" + run.name + "'";
  auto warn = [&](const std::string& w) {
    PERSEUS_LOG_WARN("{}: {}", label, w);
    ev.warnings.push_back(w);
  };

  PERSEUS_CHECK(!run.map_path.empty(), "{}: a map cloud is required", label);
  const PointCloud map_raw = ReadPly(run.map_path);
  PERSEUS_CHECK(!map_raw.empty(), "{}: the map cloud has no points", run.map_path);
  std::optional<PointCloud> target_raw;
  if (!run.target_path.empty()) {
    target_raw = ReadPly(run.target_path);
    PERSEUS_CHECK(!target_raw->empty(), "{}: the target cloud has no points", run.target_path);
  }

  // Placement in the CT frame.
  auto trajectory_alignment = [&]() {
    PERSEUS_CHECK(!run.trajectory_path.empty() && ref.gt_trajectory,
                  "{}: placement by trajectory needs the run's trajectory and a ground-truth "
                  "trajectory (--gt) in the CT frame",
                  label);
    const Trajectory est = ReadTum(run.trajectory_path);
    // Positions along a nearly straight line leave the rotation about it undetermined.
    Eigen::MatrixXd P(3, est.size());
    for (size_t i = 0; i < est.size(); ++i) P.col(i) = est.poses()[i].pose.translation();
    P.colwise() -= P.rowwise().mean();
    const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::MatrixXd>(P).singularValues();
    if (sv[0] <= 0 || sv[1] < 0.02 * sv[0]) {
      warn(fmt::format(
          "the trajectory is nearly a straight line (spread ratio {:.3g}): its alignment leaves "
          "the rotation about it undetermined; refine with --align icp",
          sv[0] > 0 ? sv[1] / sv[0] : 0.0));
    }
    return ComputeTrajectoryMetrics(est, *ref.gt_trajectory, options.trajectory).gt_from_est;
  };
  Sim3 ct_from_map;
  switch (options.placement) {
    case Placement::kTrajectory:
      ct_from_map = trajectory_alignment();
      ev.placement = "trajectory alignment (Umeyama) to the ground truth";
      break;
    case Placement::kNone:
      ev.placement = "none";
      break;
    case Placement::kKnown:
      PERSEUS_CHECK(!run.registration_path.empty(),
                    "{}: known placement needs a registration file (registration.yaml)", label);
      ct_from_map = ReadSimilarityYaml(run.registration_path, options.registration_field,
                                       options.invert_registration);
      ev.placement = "known: " + run.registration_path;
      break;
    case Placement::kIcp: {
      Sim3 initial;
      std::string from = "identity";
      if (!run.registration_path.empty()) {
        initial = ReadSimilarityYaml(run.registration_path, options.registration_field,
                                     options.invert_registration);
        from = run.registration_path;
      } else if (!run.trajectory_path.empty() && ref.gt_trajectory) {
        initial = trajectory_alignment();
        from = "the trajectory alignment";
      }
      const std::string before =
          CheckScalesAgree(TransformCloud(initial, map_raw), "initially placed map", ref.ct, "CT",
                           options.surface.scale_warning_factor);
      if (!before.empty()) warn("ICP: " + before);
      const IcpResult icp = AlignIcp(map_raw, ref.ct, initial, options.icp);
      ev.icp = icp;
      ct_from_map = icp.target_from_source;
      ev.placement = "icp (from " + from + ")";
      if (!icp.IsUsable()) {
        warn(fmt::format(
            "ICP failed: only {:.1f}% of the points found a CT point within {} mm; the metrics "
            "below describe a bad placement",
            100 * icp.fitness, options.icp.max_correspondence_distance));
      } else if (!icp.converged) {
        warn("ICP did not converge within its iterations");
      }
      break;
    }
  }
  ev.ct_from_map = ct_from_map;

  // Reconstruction metrics and the heat map.
  const PointCloud map = TransformCloud(ct_from_map, map_raw);
  std::vector<float> distances;
  std::vector<uint8_t> ct_covered, target_covered;
  ev.map = ComputeSurfaceMetrics(map, ref.ct, options.surface, &distances, "map", &ct_covered);
  for (const auto& w : ev.map->warnings) ev.warnings.push_back(w);
  if (!options.out_dir.empty()) {
    EnsureWritableDirectory(options.out_dir);
    const std::string stem = run.name.empty() ? std::string("run") : run.name;
    const PointCloud colored = ColorByDistance(map, distances, options.heatmap.max_mm);
    ev.heatmap_ply = (fs::path(options.out_dir) / (stem + "_heatmap.ply")).string();
    ev.heatmap_png = (fs::path(options.out_dir) / (stem + "_heatmap.png")).string();
    WritePly(ev.heatmap_ply, colored);
    const std::string title =
        fmt::format("{}: closest-point distance to CT (median {:.3f} mm)", stem, ev.map->median_mm);
    WritePng(ev.heatmap_png, RenderHeatmap(colored, options.heatmap, title));
    // The same in 3D, the CT (and its target) beside it as layers to turn on.
    std::vector<mapping::ViewerLayer> layers = {
        mapping::CloudLayer(fmt::format("map by distance to the CT (blue 0, red {} mm and more)",
                                        options.heatmap.max_mm),
                            colored, Color8(0, 0, 255))};
    auto hidden_in_one_colour = [&](const std::string& name, const PointCloud& cloud,
                                    const Color8& colour) {
      mapping::ViewerLayer layer{name, cloud.points, std::vector<Color8>(cloud.size(), colour)};
      layer.swatch = colour;
      layer.visible = false;
      layers.push_back(std::move(layer));
    };
    hidden_in_one_colour("CT surface", ref.ct, Color8(120, 160, 200));
    if (ref.ct_target) hidden_in_one_colour("CT target", *ref.ct_target, Color8(255, 140, 0));
    const std::string html = (fs::path(options.out_dir) / (stem + "_heatmap.html")).string();
    try {
      mapping::WriteMapViewer(html, layers, {}, title, options.viewer);
      ev.heatmap_html = html;
    } catch (const InputError& e) {
      warn(fmt::format("{} not written: {}", fs::path(html).filename().string(), e.what()));
    }
  }
  if (target_raw) {
    if (ref.ct_target) {
      ev.target = ComputeSurfaceMetrics(TransformCloud(ct_from_map, *target_raw), *ref.ct_target,
                                        options.surface, nullptr, "target", &target_covered);
      for (const auto& w : ev.target->warnings) ev.warnings.push_back(w);
    } else {
      warn("a target cloud but no CT target: target metrics skipped");
    }
  }

  if (!run.keyframes_dir.empty()) {
    const std::vector<KeyframeView> views = ReadKeyframeViews(run.keyframes_dir, run.masks_dir);
    ev.in_view =
        MeasureSurfaceInView(views, ct_from_map, ref, ct_covered, target_covered, options.in_view);
    // Segmentation precision, in the map's own frame (that of the keyframe poses).
    if (!target_raw) {
      warn("keyframes but no target cloud: segmentation precision skipped");
    } else {
      ev.segmentation = ComputeSegmentationPrecision(*target_raw, views, options.segmentation);
    }
  }

  if (!run.trajectory_path.empty()) {
    if (ref.gt_trajectory) {
      ev.trajectory = ComputeTrajectoryMetrics(ReadTum(run.trajectory_path), *ref.gt_trajectory,
                                               options.trajectory);
    } else {
      warn("a trajectory but no ground-truth trajectory: trajectory metrics skipped");
    }
  }
  if (!run.timing_path.empty()) ev.timing = ReadTimingCsv(run.timing_path);
  return ev;
}

namespace {

std::string Fixed(double v, int digits) { return fmt::format("{:.{}f}", v, digits); }

}  // namespace

std::string FormatTable(const std::vector<RunEvaluation>& runs) {
  struct Row {
    std::string name;
    std::function<std::string(const RunEvaluation&)> cell;
  };
  auto surf = [](bool target, auto f) {
    return [target, f](const RunEvaluation& r) -> std::string {
      const auto& m = target ? r.target : r.map;
      return m ? f(*m) : std::string("–");
    };
  };
  std::vector<Row> rows;
  const double threshold = runs.empty() || !runs[0].map ? 1.0 : runs[0].map->coverage_threshold_mm;
  for (bool target : {false, true}) {
    auto label = [target](const std::string& s) {
      return target ? "Target " + s
                    : std::string(1, static_cast<char>(std::toupper(s[0]))) + s.substr(1);
    };
    rows.push_back({label("median distance (mm)"),
                    surf(target, [](const SurfaceMetrics& m) { return Fixed(m.median_mm, 3); })});
    rows.push_back({label("Chamfer distance (mm)"),
                    surf(target, [](const SurfaceMetrics& m) { return Fixed(m.chamfer_mm, 3); })});
    rows.push_back({label("Hausdorff distance (mm)"), surf(target, [](const SurfaceMetrics& m) {
                      return Fixed(m.hausdorff_mm, 3);
                    })});
    rows.push_back(
        {label(fmt::format("coverage (% within {:g} mm)", threshold)),
         surf(target, [](const SurfaceMetrics& m) { return Fixed(100 * m.coverage, 1); })});
    rows.push_back({label("number of points"), surf(target, [](const SurfaceMetrics& m) {
                      return std::to_string(m.num_points);
                    })});
  }
  rows.push_back({"Surface in view of the keyframes (%)", [](const RunEvaluation& r) {
                    return r.in_view ? Fixed(100 * r.in_view->share, 1) : "–";
                  }});
  rows.push_back({fmt::format("Coverage of the surface in view (% within {:g} mm)", threshold),
                  [](const RunEvaluation& r) {
                    return r.in_view ? Fixed(100 * r.in_view->coverage, 1) : "–";
                  }});
  rows.push_back({"Segmentation precision (%)", [](const RunEvaluation& r) {
                    return r.segmentation ? Fixed(100 * r.segmentation->precision, 2) : "–";
                  }});
  rows.push_back({"ATE RMSE (mm)", [](const RunEvaluation& r) {
                    return r.trajectory ? Fixed(r.trajectory->ate_rmse, 3) : "–";
                  }});
  rows.push_back({"RPE translation RMSE (mm)", [](const RunEvaluation& r) {
                    return r.trajectory ? Fixed(r.trajectory->rpe_trans_rmse, 3) : "–";
                  }});
  rows.push_back({"Trajectory scale (alignment)", [](const RunEvaluation& r) {
                    return r.trajectory ? Fixed(r.trajectory->alignment_scale, 4) : "–";
                  }});
  rows.push_back({"Time per frame before global BA (ms)", [](const RunEvaluation& r) {
                    return r.timing ? Fixed(r.timing->ms_per_frame_before_global_ba, 1) : "–";
                  }});
  rows.push_back({"Time per frame after global BA (ms)", [](const RunEvaluation& r) {
                    return r.timing && r.timing->has_global_ba
                               ? Fixed(r.timing->ms_per_frame_after_global_ba, 1)
                               : "–";
                  }});

  // Column widths so the Markdown is aligned as plain text too.
  std::vector<std::vector<std::string>> cells;
  std::vector<std::string> header = {"Metric"};
  for (const auto& r : runs) header.push_back(r.name.empty() ? "run" : r.name);
  cells.push_back(header);
  for (const auto& row : rows) {
    std::vector<std::string> line = {row.name};
    for (const auto& r : runs) line.push_back(row.cell(r));
    cells.push_back(line);
  }
  auto width_of = [](const std::string& s) {
    size_t w = 0;  // count UTF-8 code points, not bytes
    for (unsigned char c : s) w += (c & 0xC0) != 0x80;
    return w;
  };
  std::vector<size_t> width(header.size(), 3);
  for (const auto& line : cells)
    for (size_t c = 0; c < line.size(); ++c) width[c] = std::max(width[c], width_of(line[c]));
  std::string out;
  for (size_t l = 0; l < cells.size(); ++l) {
    out += "|";
    for (size_t c = 0; c < cells[l].size(); ++c) {
      const std::string& s = cells[l][c];
      const std::string pad(width[c] - width_of(s), ' ');
      out += " " + (c == 0 ? s + pad : pad + s) + " |";
    }
    out += "\n";
    if (l == 0) {
      out += "|";
      for (size_t c = 0; c < width.size(); ++c)
        out += (c == 0 ? ":" : "-") + std::string(width[c], '-') + (c == 0 ? "-|" : ":|");
      out += "\n";
    }
  }
  return out;
}

namespace {

nlohmann::json SurfaceJson(const SurfaceMetrics& m) {
  return {{"num_points", m.num_points},
          {"num_ct_points", m.num_ct_points},
          {"median_mm", m.median_mm},
          {"chamfer_mm", m.chamfer_mm},
          {"hausdorff_mm", m.hausdorff_mm},
          {"rmse_mm", m.rmse_mm},
          {"p90_mm", m.p90_mm},
          {"coverage", m.coverage},
          {"coverage_threshold_mm", m.coverage_threshold_mm},
          {"distance", m.point_to_plane ? "point-to-plane (nearest CT point's tangent plane)"
                                        : "point-to-point (nearest CT point)"},
          {"warnings", m.warnings}};
}

nlohmann::json MatrixJson(const Mat4& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) rows.push_back({m(i, 0), m(i, 1), m(i, 2), m(i, 3)});
  return rows;
}

}  // namespace

std::string FormatJson(const std::vector<RunEvaluation>& runs, const EvaluateOptions& options) {
  nlohmann::json root;
  root["heatmap_color_scale"] = {{"colormap", "OpenCV COLORMAP_JET"},
                                 {"min_mm", 0.0},
                                 {"max_mm", options.heatmap.max_mm},
                                 {"note", "distance 0 is dark blue, max_mm and above dark red"}};
  root["runs"] = nlohmann::json::array();
  for (const RunEvaluation& r : runs) {
    nlohmann::json j;
    j["name"] = r.name;
    j["placement"] = r.placement;
    j["ct_from_map"] = {{"scale", r.ct_from_map.scale()},
                        {"matrix", MatrixJson(r.ct_from_map.Matrix())}};
    if (r.icp) {
      j["icp"] = {{"rmse_mm", r.icp->rmse},        {"fitness", r.icp->fitness},
                  {"inliers", r.icp->num_inliers}, {"iterations", r.icp->iterations},
                  {"converged", r.icp->converged}, {"usable", r.icp->IsUsable()}};
    }
    if (r.map) j["map"] = SurfaceJson(*r.map);
    if (r.target) j["target"] = SurfaceJson(*r.target);
    if (r.in_view) {
      const SurfaceInView& v = *r.in_view;
      j["in_view"] = {{"keyframes", v.keyframes},
                      {"ct_points", v.ct_points},
                      {"share", v.share},
                      {"coverage", v.coverage},
                      {"target_share", v.target_share},
                      {"target_coverage", v.target_coverage}};
    }
    if (r.segmentation) {
      const auto& s = *r.segmentation;
      nlohmann::json per = nlohmann::json::array();
      for (const auto& k : s.per_keyframe)
        per.push_back({{"t_ns", k.t_ns},
                       {"counted", k.counted},
                       {"inside", k.inside},
                       {"precision", k.precision()}});
      j["segmentation"] = {
          {"precision", s.precision},     {"num_points", s.num_points},
          {"counted_pairs", s.counted},   {"inside_pairs", s.inside},
          {"occluded_pairs", s.occluded}, {"points_never_seen", s.points_never_seen},
          {"per_keyframe", per}};
    }
    if (r.trajectory) {
      const auto& t = *r.trajectory;
      j["trajectory"] = {{"alignment", t.with_scale ? "sim3" : "se3"},
                         {"num_estimated", t.num_estimated},
                         {"num_pairs", t.num_pairs},
                         {"overlap_s", t.overlap_s},
                         {"ate_rmse", t.ate_rmse},
                         {"ate_mean", t.ate_mean},
                         {"ate_median", t.ate_median},
                         {"ate_max", t.ate_max},
                         {"rpe_trans_rmse", t.rpe_trans_rmse},
                         {"rpe_rot_rmse_deg", t.rpe_rot_rmse_deg},
                         {"alignment_scale", t.alignment_scale},
                         {"path_length_ratio", t.path_length_ratio},
                         {"gt_from_est", MatrixJson(t.gt_from_est.Matrix())}};
    }
    if (r.timing) {
      const auto& t = *r.timing;
      j["timing"] = {
          {"num_frames", t.num_frames},
          {"online_ms", t.online_ms},
          {"global_ba_ms", t.global_ba_ms},
          {"ms_per_frame_before_global_ba", t.ms_per_frame_before_global_ba},
          {"ms_per_frame_after_global_ba",
           t.has_global_ba ? nlohmann::json(t.ms_per_frame_after_global_ba) : nlohmann::json()},
          {"ms_by_phase", t.ms_by_phase}};
    }
    if (!r.heatmap_ply.empty()) {
      j["heatmap"] = {{"ply", r.heatmap_ply}, {"png", r.heatmap_png}};
      if (!r.heatmap_html.empty()) j["heatmap"]["html"] = r.heatmap_html;
    }
    j["warnings"] = r.warnings;
    root["runs"].push_back(j);
  }
  return root.dump(2) + "\n";
}

}  // namespace perseus::eval

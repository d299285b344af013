// One evaluation of one or several runs against the same ground truth (DESIGN §9), and the
// report: a table in the layout of the method's Table 1 (rows: metrics, columns: runs), JSON
// with every number, and per-run heat maps (PLY + PNG) of the closest-point distance.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "perseus/eval/heatmap.h"
#include "perseus/eval/segmentation_precision.h"
#include "perseus/eval/surface_in_view.h"
#include "perseus/eval/surface_metrics.h"
#include "perseus/eval/timing.h"
#include "perseus/eval/trajectory_metrics.h"
#include "perseus/geometry/sim3.h"
#include "perseus/mapping/map_viewer.h"
#include "perseus/registration/icp.h"

namespace perseus::eval {

enum class Placement {
  kNone,   // the map is already in the CT frame
  kKnown,  // a similarity read from a registration YAML (placement.h)
  kIcp,    // ICP with scale, from the known similarity if given, else from the trajectory
           // alignment if a trajectory and ground truth are given, else from identity
  // Umeyama alignment of the run's trajectory to the ground truth (which must then be in the CT
  // frame, as the simulator's poses_gt.tum = ct_from_cam is): map and trajectory share a frame.
  kTrajectory,
};

// The files of one run; empty strings are absent inputs.
struct RunInputs {
  std::string name;
  std::string map_path;           // map.ply (required)
  std::string target_path;        // target.ply
  std::string trajectory_path;    // trajectory.tum
  std::string registration_path;  // registration.yaml (for kKnown, or ICP's initial alignment)
  std::string timing_path;        // timing.csv
  std::string keyframes_dir;      // the folder of keyframes.json (keyframe_views_io.h)
  std::string masks_dir;          // defaults to <keyframes_dir>/masks or <keyframes_dir>/../masks
};

// A run folder as the pipeline writes it: map.ply, target.ply, trajectory.tum,
// registration.yaml, timing.csv, keyframes.json (or keyframes/keyframes.json), masks/ — the
// files that exist are used.
RunInputs RunInputsFromFolder(const std::string& name, const std::string& dir);

// The ground truth shared by all runs.
struct ReferenceInputs {
  std::string ct_path;             // ct_surface.ply (required)
  std::string ct_target_path;      // ct_target.ply
  std::string gt_trajectory_path;  // poses_gt.tum
};

struct EvaluateOptions {
  Placement placement = Placement::kKnown;
  // Field of the registration YAML (empty: ct_from_slam, base_from_slam or ct_from_map).
  std::string registration_field;
  // Use the inverse of that similarity (e.g. base_from_ct of a simulated dataset's meta.yaml for
  // a map that the pipeline registered into the robot base frame).
  bool invert_registration = false;
  IcpOptions icp;
  SurfaceMetricsOptions surface;
  SurfaceInViewOptions in_view;
  SegmentationPrecisionOptions segmentation;
  TrajectoryMetricsOptions trajectory;
  HeatmapOptions heatmap;
  // The heat map's 3D page (<name>_heatmap.html; its unit is always mm).
  mapping::MapViewerOptions viewer;
  // Folder for the per-run heat maps (<name>_heatmap.ply / .png / .html); empty: none written.
  std::string out_dir;
  bool Check() const;
};

// The CT surface the run's keyframes had in view (surface_in_view.h), their poses placed in the
// CT frame as the map is, and the map's coverage of it.
struct SurfaceInView {
  int keyframes = 0;
  size_t ct_points = 0;     // CT points in view of at least one keyframe
  double share = 0;         // of all CT points, 0..1
  double coverage = 0;      // share of those with a map point within the coverage threshold
  double target_share = 0;  // the same for the CT target (0 without one)
  double target_coverage = 0;
};

struct RunEvaluation {
  std::string name;
  std::string placement;  // "none", "known: FILE", "icp"
  Sim3 ct_from_map;
  std::optional<IcpResult> icp;
  std::optional<SurfaceMetrics> map;
  std::optional<SurfaceMetrics> target;
  std::optional<SurfaceInView> in_view;  // with keyframes
  std::optional<SegmentationPrecision> segmentation;
  std::optional<TrajectoryMetrics> trajectory;
  std::optional<TimingSummary> timing;
  // The heat map as a PLY and a picture, and in 3D in the browser with the CT beside it (empty
  // when three.js is missing: a warning says so).
  std::string heatmap_ply, heatmap_png, heatmap_html;
  std::vector<std::string> warnings;
};

// The reference clouds, read once for all runs.
struct Reference {
  PointCloud ct;
  std::optional<PointCloud> ct_target;
  std::optional<Trajectory> gt_trajectory;
};
Reference LoadReference(const ReferenceInputs& inputs);

// Evaluates one run. Throws InputError for unreadable or inconsistent inputs (an empty cloud,
// trajectories that do not overlap, a placement that fails); warnings (units that look wrong,
// an ICP that did not converge) go into `warnings` and the log.
RunEvaluation EvaluateRun(const RunInputs& run, const Reference& reference,
                          const EvaluateOptions& options);

// The table: rows are metrics, columns are runs (Markdown, also readable as plain text).
std::string FormatTable(const std::vector<RunEvaluation>& runs);

// Every number, as JSON text.
std::string FormatJson(const std::vector<RunEvaluation>& runs, const EvaluateOptions& options);

}  // namespace perseus::eval

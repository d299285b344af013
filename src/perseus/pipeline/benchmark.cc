#include "perseus/pipeline/benchmark.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "perseus/eval/placement.h"
#include "perseus/io/trajectory_io.h"
#include "perseus/io/transform_io.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/logging.h"

namespace perseus::pipeline {

namespace fs = std::filesystem;

std::vector<BenchSequence> DefaultBenchSequences() {
  // Seeds from 9001 up: the demo models were trained and validated on seeds below 1000. BPH seeds
  // 9011 and 9013 were skipped when the simulator's planner found no path 1 mm clear of their
  // walls (a median lobe closes the neck; their exploration now stops before it) and stay so, for
  // the figures to compare with the earlier ones.
  return {
      {"cao-1", sim::PhantomKind::kCao, 9001, 600, false},
      {"cao-2", sim::PhantomKind::kCao, 9002, 600, false},
      {"cao-3", sim::PhantomKind::kCao, 9003, 600, false},
      {"bph-1", sim::PhantomKind::kBph, 9012, 600, false},
      {"bph-2", sim::PhantomKind::kBph, 9014, 600, false},
      {"bph-sub", sim::PhantomKind::kBph, 9021, 600, true},
  };
}

bool BenchOptions::Check() const {
  return !sequences.empty() && !modes.empty() && !data_dir.empty() && !out_dir.empty() &&
         width > 0 && height > 0 && frames_override >= 0;
}

namespace {

const char* ModeName(SlamMode m) { return m == SlamMode::kRgb ? "RGB" : "RGB-D"; }
const char* MethodName(const BenchRun& r) {
  if (r.sfm) return "SfM";
  return r.mode == SlamMode::kRgbd && r.true_depth_prior ? "RGB-D true depth" : ModeName(r.mode);
}

std::string Stamp(const sim::SimulatorOptions& o) {
  return fmt::format(
      "simulator {} phantom {} seed {} frames {} size {}x{} difficulty {} "
      "submerged {}{}\n",
      sim::kSimulatorVersion, sim::PhantomKindName(o.phantom), o.seed, o.frames, o.width, o.height,
      sim::DifficultyName(o.difficulty), o.submerged, o.submerged ? " camera_water.yaml" : "");
}

// Renders the sequence unless an identical one is already there.
std::string EnsureDataset(const BenchSequence& seq, const BenchOptions& options) {
  sim::SimulatorOptions o;
  o.phantom = seq.phantom;
  o.seed = seq.seed;
  o.frames = options.frames_override > 0 ? options.frames_override : seq.frames;
  o.width = options.width;
  o.height = options.height;
  o.difficulty = options.difficulty;
  o.submerged = seq.submerged;
  o.calib_images = 0;
  o.overwrite = true;
  o.progress = options.progress;
  const std::string dir = options.data_dir + "/" + seq.name;
  const std::string stamp_path = dir + "/bench_stamp.txt";
  if (fs::exists(stamp_path) && ReadTextFile(stamp_path) == Stamp(o)) return dir;
  PERSEUS_LOG_INFO("bench: rendering {} ({} frames)", seq.name, o.frames);
  sim::WriteDataset(o, dir);
  WriteTextFileAtomically(stamp_path, Stamp(o));
  return dir;
}

std::string Fmt(double v, int decimals) { return fmt::format("{:.{}f}", v, decimals); }

// Scores a finished run folder against the sequence's CT exactly as for every method: the map is
// in the robot base frame, and the simulator knows where the CT is in it.
void EvaluateBenchRun(const std::string& data, BenchRun* run) {
  eval::RunInputs in = eval::RunInputsFromFolder(
      fmt::format("{} {}", run->sequence.name, MethodName(*run)), run->run_dir);
  in.masks_dir = run->run_dir + "/gt_masks";
  in.registration_path = run->run_dir + "/ct_from_map.yaml";
  // The map is in the robot base frame; the simulator's meta.yaml has base_from_ct (rigid).
  WriteTransformYaml(
      in.registration_path, "ct_from_map",
      eval::ReadSimilarityYaml(data + "/meta.yaml", "base_from_ct", /*invert=*/true).Matrix());
  eval::ReferenceInputs ref_in;
  ref_in.ct_path = data + "/ct_surface.ply";
  ref_in.ct_target_path = data + "/ct_target.ply";
  ref_in.gt_trajectory_path = data + "/poses_gt.tum";
  const eval::Reference ref = eval::LoadReference(ref_in);
  eval::EvaluateOptions eo;
  eo.placement = eval::Placement::kKnown;
  eo.registration_field = "ct_from_map";
  eo.out_dir = run->run_dir;
  run->evaluation = eval::EvaluateRun(in, ref, eo);
}

// The SfM run of one sequence: COLMAP on the same frames, registered to the same robot log.
BenchRun RunBenchSfm(const BenchSequence& seq, const std::string& data,
                     const std::string& data_error, const BenchOptions& options) {
  BenchRun run;
  run.sequence = seq;
  run.sfm = true;
  run.run_dir = fmt::format("{}/{}-sfm", options.out_dir, seq.name);
  if (!data_error.empty()) {
    run.error = data_error;
    return run;
  }
  try {
    sfm::SfmOptions o = options.sfm_options;
    o.input = data;
    o.camera_path = BenchCameraPath(data, seq);
    o.segmentation = options.models_dir + "/perseus_seg_" +
                     std::string(sim::PhantomKindName(seq.phantom)) + ".yaml";
    o.robot_log = data + "/robot.csv";
    o.handeye = data + "/handeye_gt.yaml";
    o.gt_masks = data + "/mask";
    o.out_dir = run.run_dir;
    o.preprocess = options.pipeline.preprocess;  // the frames SLAM sees
    o.progress = options.progress;
    PERSEUS_LOG_INFO("bench: {} SfM (COLMAP)", seq.name);
    run.sfm_summary = sfm::RunSfm(o);
    const sfm::SfmSummary& s = run.sfm_summary;
    // The fields the table shares with SLAM runs.
    run.summary.frames = s.frames;
    run.summary.frames_lost = s.frames - s.frames_registered;
    run.summary.keyframes = s.frames_registered;
    run.summary.points = s.points;
    run.summary.target_points = s.target_points;
    run.summary.wall_s = s.wall_s;
    run.summary.fps = s.frames / std::max(1e-9, s.wall_s);
    run.summary.ms_per_frame_before_global_ba = std::nan("");
    run.summary.ms_per_frame_after_global_ba = s.ms_per_frame;
    run.summary.registered = s.registered;
    run.summary.registration = s.registration;
    EvaluateBenchRun(data, &run);
    try {
      // Sparse depth: few marks fall on an observation, so this may measure none.
      run.fiducials = MeasureFiducialScale(run.run_dir, ReadFiducials(data + "/fiducials.csv"),
                                           ReadTum(data + "/poses_gt.tum"));
    } catch (const Error& e) {
      PERSEUS_LOG_WARN("bench: {} SfM: no fiducial scale ({})", seq.name, e.what());
    }
    run.ok = true;
  } catch (const Error& e) {
    run.error = e.what();
    PERSEUS_LOG_WARN("bench: {} SfM failed: {}", seq.name, e.what());
  }
  return run;
}

}  // namespace

std::string BenchCameraPath(const std::string& data_dir, const BenchSequence& seq) {
  return data_dir + (seq.submerged ? "/camera_water.yaml" : "/camera.yaml");
}

std::string BenchDepthCardPath(const BenchOptions& options, const BenchSequence& seq) {
  if (seq.submerged && !options.depth_under_water.empty()) return options.depth_under_water;
  return options.models_dir + "/perseus_depth.yaml";
}

std::string BenchDepthPrior(const BenchOptions& options, const BenchSequence& seq,
                            const std::string& data_dir) {
  return options.true_depth_prior ? data_dir + "/depth" : BenchDepthCardPath(options, seq);
}

sfm::SfmOptions BenchSfmOptions() {
  sfm::SfmOptions o;
  o.source.every = 5;
  o.matcher = sfm::Matcher::kSequential;
  o.overlap = 5;
  o.sift_max_features = 1024;
  return o;
}

std::vector<BenchRun> RunBench(const BenchOptions& options) {
  PERSEUS_CHECK(options.Check(), "bench: invalid options");
  EnsureWritableDirectory(options.data_dir);
  EnsureWritableDirectory(options.out_dir);
  std::vector<BenchRun> runs;
  for (const BenchSequence& seq : options.sequences) {
    std::string data;
    std::string data_error;
    try {
      data = EnsureDataset(seq, options);
    } catch (const Error& e) {
      data_error = e.what();
    }
    const std::string kind = sim::PhantomKindName(seq.phantom);
    if (options.sfm) runs.push_back(RunBenchSfm(seq, data, data_error, options));
    for (SlamMode mode : options.modes) {
      BenchRun run;
      run.sequence = seq;
      run.mode = mode;
      run.true_depth_prior = mode == SlamMode::kRgbd && options.true_depth_prior;
      run.run_dir = fmt::format("{}/{}-{}{}", options.out_dir, seq.name,
                                mode == SlamMode::kRgb ? "rgb" : "rgbd",
                                run.true_depth_prior ? "-true-depth" : "");
      if (!data_error.empty()) {
        run.error = data_error;
        runs.push_back(run);
        continue;
      }
      try {
        PipelineOptions p = options.pipeline;
        p.input = data;
        p.camera_path = BenchCameraPath(data, seq);
        p.segmentation = options.models_dir + "/perseus_seg_" + kind + ".yaml";
        p.mode = mode;
        p.depth = mode == SlamMode::kRgbd ? BenchDepthPrior(options, seq, data) : "";
        // The hand-eye calibration comes from a separate calibration session; the simulator's
        // hidden ee_from_cam stands in for its result.
        p.robot_log = data + "/robot.csv";
        p.handeye = data + "/handeye_gt.yaml";
        p.gt_masks = data + "/mask";
        p.out_dir = run.run_dir;
        p.progress = options.progress;
        PERSEUS_LOG_INFO("bench: {} {}", seq.name, ModeName(mode));
        run.summary = RunPipeline(p);

        EvaluateBenchRun(data, &run);
        run.fiducials = MeasureFiducialScale(run.run_dir, ReadFiducials(data + "/fiducials.csv"),
                                             ReadTum(data + "/poses_gt.tum"));
        run.ok = true;
      } catch (const Error& e) {
        run.error = e.what();
        PERSEUS_LOG_WARN("bench: {} {} failed: {}", seq.name, ModeName(mode), e.what());
      }
      runs.push_back(std::move(run));
    }
  }
  return runs;
}

std::string FormatBenchTables(const std::vector<BenchRun>& runs) {
  std::vector<std::string> header = {"metric"};
  for (const BenchRun& r : runs) header.push_back(r.sequence.name + " " + MethodName(r));
  std::vector<std::vector<std::string>> rows;
  auto add = [&](const std::string& name, auto&& cell) {
    std::vector<std::string> row = {name};
    for (const BenchRun& r : runs) row.push_back(r.ok ? cell(r) : std::string("failed"));
    rows.push_back(row);
  };
  auto map = [](const BenchRun& r) -> const eval::SurfaceMetrics* {
    return r.evaluation && r.evaluation->map ? &*r.evaluation->map : nullptr;
  };
  auto target = [](const BenchRun& r) -> const eval::SurfaceMetrics* {
    return r.evaluation && r.evaluation->target ? &*r.evaluation->target : nullptr;
  };
  auto opt = [](const auto* m, auto f) { return m ? f(*m) : std::string("—"); };
  add("median closest-point (mm)",
      [&](const BenchRun& r) { return opt(map(r), [](auto& m) { return Fmt(m.median_mm, 3); }); });
  add("Chamfer, one-sided (mm)",
      [&](const BenchRun& r) { return opt(map(r), [](auto& m) { return Fmt(m.chamfer_mm, 3); }); });
  add("Hausdorff, one-sided (mm)", [&](const BenchRun& r) {
    return opt(map(r), [](auto& m) { return Fmt(m.hausdorff_mm, 2); });
  });
  add("coverage within 1 mm (%)", [&](const BenchRun& r) {
    return opt(map(r), [](auto& m) { return Fmt(100.0 * m.coverage, 1); });
  });
  auto in_view = [](const BenchRun& r) -> const eval::SurfaceInView* {
    return r.evaluation && r.evaluation->in_view ? &*r.evaluation->in_view : nullptr;
  };
  add("  surface in view of the keyframes (%)", [&](const BenchRun& r) {
    return opt(in_view(r), [](auto& v) { return Fmt(100.0 * v.share, 1); });
  });
  add("  coverage of the surface in view (%)", [&](const BenchRun& r) {
    return opt(in_view(r), [](auto& v) { return Fmt(100.0 * v.coverage, 1); });
  });
  add("points", [&](const BenchRun& r) { return fmt::format("{}", r.summary.points); });
  add("target Chamfer (mm)", [&](const BenchRun& r) {
    return opt(target(r), [](auto& m) { return Fmt(m.chamfer_mm, 3); });
  });
  add("target points",
      [&](const BenchRun& r) { return fmt::format("{}", r.summary.target_points); });
  add("segmentation precision (%)", [&](const BenchRun& r) {
    return r.evaluation && r.evaluation->segmentation
               ? Fmt(100.0 * r.evaluation->segmentation->precision, 1)
               : std::string("—");
  });
  add("trajectory ATE, Sim3-aligned (mm)", [&](const BenchRun& r) {
    return r.evaluation && r.evaluation->trajectory ? Fmt(r.evaluation->trajectory->ate_rmse, 3)
                                                    : std::string("—");
  });
  // SfM has no online pass: its whole time per frame is its "after BA" time.
  add("time per frame before global BA (ms)", [&](const BenchRun& r) {
    return r.sfm ? std::string("—") : Fmt(r.summary.ms_per_frame_before_global_ba, 1);
  });
  add("time per frame after global BA (ms)",
      [&](const BenchRun& r) { return Fmt(r.summary.ms_per_frame_after_global_ba, 1); });
  add("frames per second (live, streaming)",
      [&](const BenchRun& r) { return r.sfm ? std::string("—") : Fmt(r.summary.live_fps, 1); });
  add("frames per second (whole run)", [&](const BenchRun& r) { return Fmt(r.summary.fps, 1); });
  add("keyframes / frames lost", [&](const BenchRun& r) {
    return fmt::format("{} / {}", r.summary.keyframes, r.summary.frames_lost);
  });
  add("frames registered (SfM) / tracked", [&](const BenchRun& r) {
    return fmt::format("{} / {}", r.summary.frames - r.summary.frames_lost, r.summary.frames);
  });

  std::vector<std::vector<std::string>> reg;
  auto add_reg = [&](const std::string& name, auto&& cell) {
    std::vector<std::string> row = {name};
    for (const BenchRun& r : runs) row.push_back(r.ok ? cell(r) : std::string("failed"));
    reg.push_back(row);
  };
  add_reg("scale vs fiducials (%)", [](const BenchRun& r) {
    return r.fiducials && r.fiducials->measured > 0 ? Fmt(100.0 * r.fiducials->mean_ratio, 2)
                                                    : std::string("—");
  });
  add_reg("  standard error over the pairs (%)", [](const BenchRun& r) {
    return r.fiducials && r.fiducials->measured > 1
               ? Fmt(100.0 * r.fiducials->ratio_standard_error(), 2)
               : std::string("—");
  });
  add_reg("  with the true depth at the marks (%)", [](const BenchRun& r) {
    return r.fiducials && r.fiducials->measured > 0
               ? Fmt(100.0 * r.fiducials->mean_ratio_true_depth, 2)
               : std::string("—");
  });
  add_reg("fiducial pairs measured", [](const BenchRun& r) {
    return r.fiducials ? fmt::format("{}/{}", r.fiducials->measured, r.fiducials->pairs.size())
                       : std::string("—");
  });
  add_reg("registration RMSE (mm)",
          [](const BenchRun& r) { return Fmt(r.summary.registration.position_rmse_mm, 3); });
  add_reg("registration scale (mm/unit)",
          [](const BenchRun& r) { return Fmt(r.summary.registration.base_from_slam.scale(), 4); });
  add_reg("clock offset found (ms)",
          [](const BenchRun& r) { return Fmt(r.summary.registration.time_offset_ns * 1e-6, 1); });
  add_reg("scale drift vs robot (%)", [](const BenchRun& r) {
    const auto& d = r.summary.scale_drift;
    return r.summary.scale_drift_corrected
               ? fmt::format("{:+.1f} / {:+.1f}", 100 * (d.min_scale - 1), 100 * (d.max_scale - 1))
               : std::string("—");
  });
  add_reg("RMSE after drift correction (mm)", [](const BenchRun& r) {
    return r.summary.scale_drift_corrected ? Fmt(r.summary.scale_drift.rmse_after_mm, 3)
                                           : std::string("—");
  });

  auto render = [&](const std::string& title, const std::vector<std::vector<std::string>>& body) {
    std::vector<size_t> width(header.size(), 0);
    for (size_t c = 0; c < header.size(); ++c) width[c] = header[c].size();
    for (const auto& row : body) {
      for (size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
    }
    std::string t = title + "\n\n";
    auto line = [&](const std::vector<std::string>& row) {
      t += "|";
      for (size_t c = 0; c < row.size(); ++c) {
        t += c == 0 ? fmt::format(" {:<{}} |", row[c], width[c])
                    : fmt::format(" {:>{}} |", row[c], width[c]);
      }
      t += "\n";
    };
    line(header);
    t += "|";
    for (size_t c = 0; c < header.size(); ++c) {
      t += std::string(width[c] + 1, '-') + (c == 0 ? "-|" : ":|");
    }
    t += "\n";
    for (const auto& row : body) line(row);
    return t;
  };
  std::string out = render(
      "Table 1: reconstruction against CT (map in the CT frame through the "
      "robot registration)",
      rows);
  out += "\n" + render("Registration and scale", reg);
  for (const BenchRun& r : runs) {
    if (!r.ok) out += fmt::format("\n{} {} failed: {}", r.sequence.name, MethodName(r), r.error);
  }
  return out;
}

std::string FormatBenchJson(const std::vector<BenchRun>& runs) {
  nlohmann::json j = nlohmann::json::array();
  for (const BenchRun& r : runs) {
    nlohmann::json e;
    e["sequence"] = r.sequence.name;
    e["seed"] = r.sequence.seed;
    e["mode"] = MethodName(r);
    e["ok"] = r.ok;
    if (!r.ok) e["error"] = r.error;
    e["run_dir"] = r.run_dir;
    if (r.ok) {
      e["summary"] = nlohmann::json::parse(ReadTextFile(r.run_dir + "/summary.json"));
      if (r.evaluation) {
        e["evaluation"] = nlohmann::json::parse(
            eval::FormatJson({*r.evaluation}, eval::EvaluateOptions{}))["runs"][0];
      }
      if (r.fiducials) {
        e["fiducial_scale_ratio"] = r.fiducials->mean_ratio;
        e["fiducial_pairs_measured"] = r.fiducials->measured;
        e["fiducial_ratio_sd"] = r.fiducials->ratio_sd;
        e["fiducial_ratio_standard_error"] = r.fiducials->ratio_standard_error();
        e["fiducial_scale_ratio_true_depth"] = r.fiducials->mean_ratio_true_depth;
        nlohmann::json pairs = nlohmann::json::array();
        for (const FiducialPair& p : r.fiducials->pairs)
          pairs.push_back({{"id", p.id},
                           {"true_mm", p.true_mm},
                           {"estimated_mm", p.estimated_mm},
                           {"estimated_true_depth_mm", p.estimated_true_depth_mm},
                           {"views_a", p.views_a},
                           {"views_b", p.views_b}});
        e["fiducial_pairs"] = pairs;
      }
    }
    j.push_back(e);
  }
  return j.dump(2) + "\n";
}

}  // namespace perseus::pipeline

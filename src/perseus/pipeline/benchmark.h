// The benchmark and the demo (DESIGN §10, issue 8): simulated phantoms with complete ground truth,
// the full pipeline in RGB and RGB-D mode with the shipped demo models and the simulated robot
// log, scored by `eval` against the phantom's CT, printed in the layout of the method's Table 1
// plus a registration table. Each sequence also gets a structure-from-motion run (COLMAP, issue 9)
// on the same frames, registered to the same robot log and scored by the same evaluation: the
// table shows SfM, RGB SLAM and RGB-D SLAM side by side, and "failed" where a run failed (no
// COLMAP installed, no model, too few frames registered).
//
// The benchmark definition (sequences, seeds, lengths) is DefaultBenchSequences(): three CAO and
// two BPH phantoms and one submerged BPH phantom of 600 frames at 30 fps, fixed seeds that the
// demo models were not trained on.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "perseus/eval/evaluate.h"
#include "perseus/pipeline/fiducials.h"
#include "perseus/pipeline/pipeline.h"
#include "perseus/sfm/sfm.h"
#include "perseus/sim/dataset.h"

namespace perseus::pipeline {

struct BenchSequence {
  std::string name;  // "cao-1", ...
  sim::PhantomKind phantom = sim::PhantomKind::kCao;
  uint64_t seed = 0;
  int frames = 600;
  // Under water; its runs use the dataset's camera_water.yaml (calibrated under water).
  bool submerged = false;
};

std::vector<BenchSequence> DefaultBenchSequences();

// The calibration a sequence's runs use: under water the one made with the board under water,
// camera_water.yaml (the in-air one misplaces every ray by the port's refraction: the focal
// length under water is about 1.33 times longer); camera.yaml otherwise.
std::string BenchCameraPath(const std::string& data_dir, const BenchSequence& seq);

// The bench's SfM settings: every 5th frame, sequential matching with an overlap of 5, at most
// 1,024 SIFT features per frame (matching time grows with its square).
sfm::SfmOptions BenchSfmOptions();

struct BenchOptions {
  std::vector<BenchSequence> sequences = DefaultBenchSequences();
  std::vector<SlamMode> modes = {SlamMode::kRgb, SlamMode::kRgbd};
  std::string data_dir;    // rendered datasets (reused when present and complete)
  std::string out_dir;     // runs, evaluations, tables
  std::string models_dir;  // the demo models: perseus_seg_cao.yaml, perseus_seg_bph.yaml,
                           // perseus_depth.yaml
  // The depth model card of the submerged sequences' RGB-D runs; empty = models_dir's
  // perseus_depth.yaml, as in air. models/perseus_depth_water.yaml is trained for them: better
  // depth per frame, not (yet) better maps (models/README.md, "Under water").
  std::string depth_under_water;
  // The RGB-D runs take each sequence's rendered true depth (its depth/ folder) as a measured
  // prior in place of the depth model: what SLAM, the map and the registration reach when the
  // depth is right, which separates their errors from the model's. The columns say "RGB-D true
  // depth" and the runs go to <sequence>-rgbd-true-depth.
  bool true_depth_prior = false;
  int width = 640, height = 480;
  sim::Difficulty difficulty = sim::Difficulty::kReal;
  int frames_override = 0;   // > 0: every sequence this long (quick runs)
  PipelineOptions pipeline;  // input/camera/models/robot/out are filled per run
  // The SfM column: one COLMAP run per sequence before the SLAM runs (input/camera/models/robot/
  // out are filled per run). BenchSfmOptions() keeps it to about two minutes per 600-frame
  // sequence on 2 cores.
  bool sfm = true;
  sfm::SfmOptions sfm_options = BenchSfmOptions();
  ProgressOptions progress;
  bool Check() const;
};

// The depth model card a sequence's RGB-D runs use (BenchOptions::depth_under_water).
std::string BenchDepthCardPath(const BenchOptions& options, const BenchSequence& seq);
// The depth prior of a sequence's RGB-D runs, rendered to `data_dir`: the model card, or with
// BenchOptions::true_depth_prior the sequence's depth/ folder.
std::string BenchDepthPrior(const BenchOptions& options, const BenchSequence& seq,
                            const std::string& data_dir);

struct BenchRun {
  BenchSequence sequence;
  SlamMode mode = SlamMode::kRgb;  // SLAM runs
  bool sfm = false;                // the SfM run of the sequence (mode unused)
  bool true_depth_prior = false;   // RGB-D with the rendered true depth (BenchOptions)
  std::string run_dir;
  bool ok = false;
  std::string error;            // when !ok
  RunSummary summary;           // SLAM; for SfM the shared fields (points, times, registration)
  sfm::SfmSummary sfm_summary;  // SfM only
  std::optional<eval::RunEvaluation> evaluation;
  std::optional<FiducialScale> fiducials;
  double handeye_error_mm = 0, handeye_error_deg = 0;
};

// Renders (or reuses) each sequence, runs SfM (unless options.sfm is false) and each mode,
// evaluates. A run that fails is recorded
// with its error and the others go on.
std::vector<BenchRun> RunBench(const BenchOptions& options);

// Table 1 (rows: metrics; columns: sequence × method) and the registration table.
std::string FormatBenchTables(const std::vector<BenchRun>& runs);
std::string FormatBenchJson(const std::vector<BenchRun>& runs);

}  // namespace perseus::pipeline

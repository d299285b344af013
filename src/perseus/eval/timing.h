// Per-frame timings of a run, from `timing.csv` in the run folder (written by the pipeline).
//
// Format: CSV with the header `frame,t_ns,phase,ms`, one row per frame and phase:
//   frame  int, the frame index; -1 for work after the online pass (global_ba, mapping, ...)
//   t_ns   int, the frame's timestamp (0 if none)
//   phase  text: any name (`preprocess`, `depth`, `track`, ...; `global_ba` for the final global
//          bundle adjustment, reported separately)
//   ms     wall-clock milliseconds (≥ 0)
// Time per frame before the global BA = sum of the rows with frame ≥ 0 / number of distinct
// frames; after the global BA = sum of all rows (the frame -1 rows and any global_ba row
// included) / number of distinct frames.
//
// Also read: `frames.csv` as `perseus run` writes it (header starting
// `t_ns,status,keyframe,time_ms`): one row per frame with its online time; it has no global BA
// time, so only the time per frame before the global BA is known (has_global_ba = false).
#pragma once

#include <map>
#include <string>

namespace perseus::eval {

struct TimingSummary {
  int num_frames = 0;
  double online_ms = 0;     // sum of the per-frame rows (frame >= 0, not global_ba)
  double after_ms = 0;      // sum of the rows after the online pass (frame -1 or global_ba)
  double global_ba_ms = 0;  // sum of the global_ba rows (part of after_ms)
  double ms_per_frame_before_global_ba = 0;
  double ms_per_frame_after_global_ba = 0;  // meaningful only with has_global_ba
  bool has_global_ba = false;
  std::map<std::string, double> ms_by_phase;  // totals
};

// Either format, told apart by the header. Throws InputError naming the file and line for an
// unknown header, a bad row or no frames.
TimingSummary ReadTimingCsv(const std::string& path);

}  // namespace perseus::eval

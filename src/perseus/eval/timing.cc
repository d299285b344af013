#include "perseus/eval/timing.h"

#include <cmath>
#include <set>
#include <sstream>

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus::eval {

namespace {

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return {};
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

}  // namespace

TimingSummary ReadTimingCsv(const std::string& path) {
  std::istringstream in(ReadTextFile(path));
  std::string line;
  int line_no = 0;
  bool header = false;
  bool run_frames = false;  // frames.csv of perseus run
  TimingSummary t;
  std::set<int64_t> frames;
  while (std::getline(in, line)) {
    ++line_no;
    line = Trim(line);
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cols;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cols.push_back(Trim(c));
    if (!header) {
      run_frames =
          cols.size() >= 4 && cols[0] == "t_ns" && cols[1] == "status" && cols[3] == "time_ms";
      PERSEUS_CHECK(
          run_frames || cols == std::vector<std::string>({"frame", "t_ns", "phase", "ms"}),
          "{}: line {}: expected the header 'frame,t_ns,phase,ms' (or frames.csv's "
          "'t_ns,status,keyframe,time_ms,...'), found '{}'",
          path, line_no, line);
      header = true;
      continue;
    }
    if (run_frames) {
      // frames.csv: one row per frame, time in the 4th column.
      PERSEUS_CHECK(cols.size() >= 4, "{}: line {}: expected at least 4 columns, found {}", path,
                    line_no, cols.size());
      double ms = 0;
      try {
        size_t used = 0;
        ms = std::stod(cols[3], &used);
        PERSEUS_CHECK(used == cols[3].size(), "{}: line {}: bad time_ms '{}'", path, line_no,
                      cols[3]);
      } catch (const std::logic_error&) {
        PERSEUS_THROW_INPUT("{}: line {}: expected a number in column time_ms, found '{}'", path,
                            line_no, cols[3]);
      }
      PERSEUS_CHECK(std::isfinite(ms) && ms >= 0, "{}: line {}: expected time_ms >= 0, found {}",
                    path, line_no, cols[3]);
      t.online_ms += ms;
      t.ms_by_phase["frame"] += ms;
      frames.insert(static_cast<int64_t>(frames.size()));
      continue;
    }
    PERSEUS_CHECK(cols.size() == 4, "{}: line {}: expected 4 columns, found {}", path, line_no,
                  cols.size());
    int64_t frame = 0;
    double ms = 0;
    try {
      size_t used = 0;
      frame = std::stoll(cols[0], &used);
      PERSEUS_CHECK(used == cols[0].size(), "{}: line {}: bad frame '{}'", path, line_no, cols[0]);
      ms = std::stod(cols[3], &used);
      PERSEUS_CHECK(used == cols[3].size(), "{}: line {}: bad ms '{}'", path, line_no, cols[3]);
    } catch (const std::logic_error&) {
      PERSEUS_THROW_INPUT("{}: line {}: expected numbers in columns frame and ms, found '{}'", path,
                          line_no, line);
    }
    PERSEUS_CHECK(std::isfinite(ms) && ms >= 0, "{}: line {}: expected ms >= 0, found {}", path,
                  line_no, cols[3]);
    PERSEUS_CHECK(!cols[2].empty(), "{}: line {}: empty phase", path, line_no);
    t.ms_by_phase[cols[2]] += ms;
    if (cols[2] == "global_ba") t.global_ba_ms += ms;
    if (cols[2] == "global_ba" || frame < 0) {
      t.after_ms += ms;
    } else {
      t.online_ms += ms;
      frames.insert(frame);
    }
  }
  PERSEUS_CHECK(header, "{}: empty (expected the header 'frame,t_ns,phase,ms')", path);
  PERSEUS_CHECK(!frames.empty(), "{}: no per-frame rows", path);
  t.num_frames = static_cast<int>(frames.size());
  t.ms_per_frame_before_global_ba = t.online_ms / t.num_frames;
  t.has_global_ba = !run_frames;
  t.ms_per_frame_after_global_ba = (t.online_ms + t.after_ms) / t.num_frames;
  return t;
}

}  // namespace perseus::eval

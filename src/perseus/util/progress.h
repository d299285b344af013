// Progress of long work. On a terminal it redraws one bar line in place
// ("simulate  [#######.......]  120/600  35.2 it/s  ETA 13 s"); elsewhere (a log file, CI)
// it prints a plain line every `plain_interval_s` seconds and at the end.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "perseus/util/timer.h"

namespace perseus {

struct ProgressOptions {
  // Where to draw; nullptr disables all output (library use, tests).
  std::FILE* stream = stderr;
  // Force the plain periodic-line mode even on a terminal.
  bool force_plain = false;
  // Seconds between plain lines.
  double plain_interval_s = 5.0;
  // Width of the bar in characters.
  int bar_width = 30;
};

class ProgressReporter {
 public:
  ProgressReporter(std::string label, int64_t total, ProgressOptions options = {});
  ~ProgressReporter();
  ProgressReporter(const ProgressReporter&) = delete;
  ProgressReporter& operator=(const ProgressReporter&) = delete;

  // Sets the number of finished items (clamped to total) and an optional status text.
  void Update(int64_t done, const std::string& status = {});
  void Increment(const std::string& status = {}) { Update(done_ + 1, status); }
  // Draws the final state and ends the line. Called by the destructor if not called before.
  void Finish(const std::string& status = {});

  int64_t done() const { return done_; }
  bool is_terminal() const { return terminal_; }

  // The text of one progress line (no control characters); public for tests.
  std::string Line(const std::string& status) const;

 private:
  void Draw(const std::string& status, bool final_line);

  std::string label_;
  int64_t total_;
  ProgressOptions options_;
  bool terminal_ = false;
  bool finished_ = false;
  int64_t done_ = 0;
  Stopwatch watch_;
  double last_draw_s_ = -1e9;
};

}  // namespace perseus

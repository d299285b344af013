#include "perseus/util/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace perseus {

ProgressReporter::ProgressReporter(std::string label, int64_t total, ProgressOptions options)
    : label_(std::move(label)), total_(std::max<int64_t>(total, 0)), options_(options) {
  if (options_.stream != nullptr && !options_.force_plain) {
    terminal_ = isatty(fileno(options_.stream)) != 0;
  }
}

ProgressReporter::~ProgressReporter() {
  if (!finished_) Finish();
}

std::string ProgressReporter::Line(const std::string& status) const {
  const double elapsed = watch_.ElapsedSeconds();
  const double rate = elapsed > 0 ? static_cast<double>(done_) / elapsed : 0.0;
  std::string line = label_;
  if (total_ > 0) {
    const double frac = static_cast<double>(done_) / static_cast<double>(total_);
    const int filled = static_cast<int>(std::round(frac * options_.bar_width));
    line += fmt::format("  [{}{}]  {}/{}", std::string(filled, '#'),
                        std::string(options_.bar_width - filled, '.'), done_, total_);
  } else {
    line += fmt::format("  {}", done_);
  }
  line += fmt::format("  {:.1f} it/s", rate);
  if (total_ > 0 && rate > 0 && done_ < total_) {
    line += fmt::format("  ETA {:.0f} s", static_cast<double>(total_ - done_) / rate);
  } else if (done_ >= total_ && total_ > 0) {
    line += fmt::format("  {:.1f} s", elapsed);
  }
  if (!status.empty()) line += "  " + status;
  return line;
}

void ProgressReporter::Update(int64_t done, const std::string& status) {
  done_ = total_ > 0 ? std::min(done, total_) : done;
  if (options_.stream == nullptr) return;
  const double now = watch_.ElapsedSeconds();
  const double interval = terminal_ ? 0.1 : options_.plain_interval_s;
  // The completed state is Finish()'s to draw (the destructor's at the latest), once.
  if (total_ > 0 && done_ == total_ && status.empty()) return;
  if (now - last_draw_s_ >= interval) {
    last_draw_s_ = now;
    Draw(status, false);
  }
}

void ProgressReporter::Finish(const std::string& status) {
  if (finished_) return;
  finished_ = true;
  if (options_.stream == nullptr) return;
  Draw(status, true);
}

void ProgressReporter::Draw(const std::string& status, bool final_line) {
  const std::string line = Line(status);
  if (terminal_) {
    // \r returns to the start of the line, \x1b[K clears what a longer line left behind.
    std::fprintf(options_.stream, "\r%s\x1b[K%s", line.c_str(), final_line ? "\n" : "");
  } else {
    std::fprintf(options_.stream, "%s\n", line.c_str());
  }
  std::fflush(options_.stream);
}

}  // namespace perseus

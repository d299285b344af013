#include "perseus/io/trajectory_io.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <vector>

#include <fmt/format.h>

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus {

int64_t ParseSecondsToNs(const std::string& text, const std::string& where) {
  size_t i = 0;
  bool negative = false;
  if (i < text.size() && (text[i] == '-' || text[i] == '+')) negative = text[i++] == '-';
  int64_t whole = 0, frac = 0;
  int digits = 0, frac_digits = 0;
  while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i]))) {
    whole = whole * 10 + (text[i++] - '0');
    ++digits;
    PERSEUS_CHECK(digits <= 11, "{}: timestamp '{}' is too large for seconds", where, text);
  }
  if (i < text.size() && text[i] == '.') {
    ++i;
    while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i]))) {
      if (frac_digits < 9) {
        frac = frac * 10 + (text[i] - '0');
        ++frac_digits;
      }
      ++i;
      ++digits;
    }
  }
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    // Scientific notation: fall back to double precision.
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    PERSEUS_CHECK(end != nullptr && *end == '\0' && std::isfinite(v),
                  "{}: timestamp '{}' is not a number", where, text);
    return static_cast<int64_t>(std::llround(v * 1e9));
  }
  PERSEUS_CHECK(digits > 0 && i == text.size(), "{}: timestamp '{}' is not a number", where, text);
  for (int k = frac_digits; k < 9; ++k) frac *= 10;
  const int64_t ns = whole * 1'000'000'000LL + frac;
  return negative ? -ns : ns;
}

std::string FormatNsAsSeconds(int64_t t_ns) {
  const bool negative = t_ns < 0;
  const uint64_t a = negative ? static_cast<uint64_t>(-t_ns) : static_cast<uint64_t>(t_ns);
  return fmt::format("{}{}.{:09d}", negative ? "-" : "", a / 1'000'000'000ULL,
                     a % 1'000'000'000ULL);
}

void WriteTum(const std::string& path, const Trajectory& traj) {
  std::string text = "# PERSEUS trajectory (TUM): t_s tx ty tz qx qy qz qw, world_from_cam\n";
  for (const StampedPose& p : traj.poses()) {
    const auto v = ToTum(p.pose);
    text += fmt::format("{} {:.9g} {:.9g} {:.9g} {:.9f} {:.9f} {:.9f} {:.9f}\n",
                        FormatNsAsSeconds(p.t_ns), v[0], v[1], v[2], v[3], v[4], v[5], v[6]);
  }
  WriteTextFileAtomically(path, text);
}

Trajectory ReadTum(const std::string& path) {
  const std::string text = ReadTextFile(path);
  std::istringstream in(text);
  std::string line;
  std::vector<StampedPose> poses;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ls(line);
    std::vector<std::string> cols;
    for (std::string c; ls >> c;) cols.push_back(c);
    const std::string where = fmt::format("{}: line {}", path, line_no);
    PERSEUS_CHECK(cols.size() == 8, "{}: expected 8 columns (t tx ty tz qx qy qz qw), found {}",
                  where, cols.size());
    Eigen::Matrix<double, 7, 1> v;
    for (int k = 0; k < 7; ++k) {
      char* end = nullptr;
      v[k] = std::strtod(cols[k + 1].c_str(), &end);
      PERSEUS_CHECK(end != nullptr && *end == '\0' && std::isfinite(v[k]),
                    "{}: column {} ('{}') is not a finite number", where, k + 2, cols[k + 1]);
    }
    const double qn = v.tail<4>().norm();
    PERSEUS_CHECK(std::abs(qn - 1.0) < 1e-3, "{}: quaternion must have unit norm, found norm {}",
                  where, qn);
    const int64_t t_ns = ParseSecondsToNs(cols[0], where);
    PERSEUS_CHECK(poses.empty() || t_ns > poses.back().t_ns,
                  "{}: timestamps must increase ({} after {})", where, cols[0],
                  poses.empty() ? std::string() : FormatNsAsSeconds(poses.back().t_ns));
    poses.push_back({t_ns, FromTum(v)});
  }
  PERSEUS_CHECK(!poses.empty(), "{}: no poses in the file", path);
  return Trajectory(std::move(poses));
}

}  // namespace perseus

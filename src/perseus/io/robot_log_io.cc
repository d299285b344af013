#include "perseus/io/robot_log_io.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <vector>

#include <fmt/format.h>

#include "perseus/io/trajectory_io.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus {

namespace {
constexpr const char* kHeader = "t_ns,x_mm,y_mm,z_mm,qx,qy,qz,qw";
}

void WriteRobotLog(const std::string& path, const Trajectory& base_from_ee) {
  std::string text = std::string(kHeader) + "\n";
  for (const StampedPose& p : base_from_ee.poses()) {
    const auto v = ToTum(p.pose);
    text += fmt::format("{},{:.6f},{:.6f},{:.6f},{:.9f},{:.9f},{:.9f},{:.9f}\n", p.t_ns, v[0], v[1],
                        v[2], v[3], v[4], v[5], v[6]);
  }
  WriteTextFileAtomically(path, text);
}

Trajectory ReadRobotLog(const std::string& path) {
  const std::string text = ReadTextFile(path);
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  // Find the first non-comment line: a CSV header, or TUM data.
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t first = line.find_first_not_of(" \t");
    if (first != std::string::npos && line[first] != '#') break;
  }
  PERSEUS_CHECK(!line.empty(), "{}: robot log is empty", path);
  if (line.find(',') == std::string::npos) return ReadTum(path);

  std::string header = line;
  header.erase(std::remove(header.begin(), header.end(), ' '), header.end());
  PERSEUS_CHECK(header == kHeader, "{}: line {}: expected the header '{}', found '{}'", path,
                line_no, kHeader, line);
  std::vector<StampedPose> poses;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    const std::string where = fmt::format("{}: line {}", path, line_no);
    std::vector<std::string> cols;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cols.push_back(c);
    PERSEUS_CHECK(cols.size() == 8, "{}: expected 8 comma-separated columns, found {}", where,
                  cols.size());
    char* end = nullptr;
    const long long t_ns = std::strtoll(cols[0].c_str(), &end, 10);
    PERSEUS_CHECK(end != nullptr && *end == '\0' && !cols[0].empty(),
                  "{}: column t_ns ('{}') is not an integer of nanoseconds", where, cols[0]);
    Eigen::Matrix<double, 7, 1> v;
    static const char* kNames[] = {"x_mm", "y_mm", "z_mm", "qx", "qy", "qz", "qw"};
    for (int k = 0; k < 7; ++k) {
      v[k] = std::strtod(cols[k + 1].c_str(), &end);
      PERSEUS_CHECK(end != nullptr && *end == '\0' && std::isfinite(v[k]),
                    "{}: column {} ('{}') is not a finite number", where, kNames[k], cols[k + 1]);
    }
    const double qn = v.tail<4>().norm();
    PERSEUS_CHECK(std::abs(qn - 1.0) < 1e-3, "{}: quaternion must have unit norm, found {}", where,
                  qn);
    PERSEUS_CHECK(poses.empty() || t_ns > poses.back().t_ns, "{}: t_ns must increase", where);
    poses.push_back({t_ns, FromTum(v)});
  }
  PERSEUS_CHECK(!poses.empty(), "{}: robot log has a header but no rows", path);
  return Trajectory(std::move(poses));
}

}  // namespace perseus

#include "perseus/pipeline/fiducials.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include <fmt/format.h>

#include "perseus/eval/keyframe_views_io.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus::pipeline {

std::vector<Fiducial> ReadFiducials(const std::string& path) {
  std::istringstream in(ReadTextFile(path));
  std::string line;
  std::getline(in, line);
  PERSEUS_CHECK(line.rfind("id,x1_mm", 0) == 0,
                "{}: line 1: expected the header id,x1_mm,y1_mm,z1_mm,x2_mm,y2_mm,z2_mm,"
                "distance_mm",
                path);
  std::vector<Fiducial> out;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::vector<double> v;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) {
      char* end = nullptr;
      v.push_back(std::strtod(c.c_str(), &end));
      PERSEUS_CHECK(end != c.c_str() && std::isfinite(v.back()),
                    "{}: line {}: '{}' is not a number", path, line_no, c);
    }
    PERSEUS_CHECK(v.size() == 8, "{}: line {}: expected 8 columns, found {}", path, line_no,
                  v.size());
    PERSEUS_CHECK(v[7] > 0, "{}: line {}: distance_mm must be positive", path, line_no);
    out.push_back({static_cast<int>(v[0]), Vec3(v[1], v[2], v[3]), Vec3(v[4], v[5], v[6]), v[7]});
  }
  PERSEUS_CHECK(!out.empty(), "{}: no fiducials", path);
  return out;
}

namespace {

// Where a CT point is in the map's frame, as the run reconstructs it: the mean over the keyframes
// that see it, weighted by 1 / depth² (a depth's error grows with the distance — in proportion
// for a learned prior, with its square for triangulation — so a mark seen up close and the same
// mark seen far down the lumen are not worth the same); and, from the same views and weights,
// where it would be with the true depth at its pixels.
struct Located {
  int views = 0;  // 0: no keyframe sees the point
  Vec3 p_map = Vec3::Zero();
  Vec3 p_map_true_depth = Vec3::Zero();
};

Located Locate(const Vec3& p_ct, const std::vector<eval::KeyframeView>& views,
               const Trajectory& ct_from_cam) {
  Located out;
  double weight = 0;
  for (const eval::KeyframeView& v : views) {
    if (v.depth.empty()) continue;
    const auto gt = ct_from_cam.At(v.t_ns);
    if (!gt) continue;
    const Vec3 p_cam = gt->Inverse() * p_ct;
    if (p_cam.z() <= 0) continue;
    const PinholeCamera& c = v.camera;
    const double u = c.fx() * p_cam.x() / p_cam.z() + c.cx();
    const double w = c.fy() * p_cam.y() / p_cam.z() + c.cy();
    const int ui = static_cast<int>(std::lround(u)), vi = static_cast<int>(std::lround(w));
    if (ui < 0 || vi < 0 || ui >= c.width() || vi >= c.height()) continue;
    const float d = v.depth.at<float>(vi, ui);
    if (!(d > 0)) continue;
    // Visible and reconstructed at about the right depth (an occluded mark would be far off).
    if (std::abs(d - p_cam.z()) > 0.25 * p_cam.z()) continue;
    const Vec3 ray((u - c.cx()) / c.fx(), (w - c.cy()) / c.fy(), 1.0);
    const double wd = 1.0 / (static_cast<double>(d) * d);
    out.p_map += wd * (v.world_from_cam * (d * ray));
    out.p_map_true_depth += wd * (v.world_from_cam * (p_cam.z() * ray));
    weight += wd;
    ++out.views;
  }
  if (out.views > 0) {
    out.p_map /= weight;
    out.p_map_true_depth /= weight;
  }
  return out;
}

}  // namespace

FiducialScale MeasureFiducialScale(const std::string& run_dir,
                                   const std::vector<Fiducial>& fiducials,
                                   const Trajectory& ct_from_cam) {
  const std::vector<eval::KeyframeView> views =
      eval::ReadKeyframeViews(run_dir + "/keyframes", run_dir + "/masks");
  FiducialScale out;
  std::vector<double> ratios, ratios_true_depth;
  for (const Fiducial& f : fiducials) {
    FiducialPair p;
    p.id = f.id;
    p.true_mm = f.distance_mm;
    const Located a = Locate(f.a_ct, views, ct_from_cam);
    const Located b = Locate(f.b_ct, views, ct_from_cam);
    p.views_a = a.views;
    p.views_b = b.views;
    if (a.views > 0 && b.views > 0) {
      p.estimated_mm = (a.p_map - b.p_map).norm();
      p.estimated_true_depth_mm = (a.p_map_true_depth - b.p_map_true_depth).norm();
      ratios.push_back(p.estimated_mm / p.true_mm);
      ratios_true_depth.push_back(p.estimated_true_depth_mm / p.true_mm);
    }
    out.pairs.push_back(p);
  }
  out.measured = static_cast<int>(ratios.size());
  if (out.measured == 0) return out;
  double sum = 0, sum_err = 0, sum_true_depth = 0;
  for (int i = 0; i < out.measured; ++i) {
    sum += ratios[i];
    sum_err += std::abs(ratios[i] - 1.0);
    sum_true_depth += ratios_true_depth[i];
  }
  out.mean_ratio = sum / out.measured;
  out.mean_abs_error_pct = 100.0 * sum_err / out.measured;
  out.mean_ratio_true_depth = sum_true_depth / out.measured;
  if (out.measured > 1) {
    double ss = 0;
    for (double r : ratios) ss += (r - out.mean_ratio) * (r - out.mean_ratio);
    out.ratio_sd = std::sqrt(ss / (out.measured - 1));
  }
  return out;
}

}  // namespace perseus::pipeline

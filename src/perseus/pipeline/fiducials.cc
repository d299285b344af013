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

// The reconstructed position of a CT point in the map's frame: the mean over the keyframes that
// see it, weighted by 1 / depth² (a depth's error grows with the distance — in proportion for a
// learned prior, with its square for triangulation — so a mark seen up close and the same mark
// seen far down the lumen are not worth the same); false if no keyframe sees it.
// With `true_depth` each view's point is placed at the true depth of the mark instead (the
// weights and the views are the same).
bool Locate(const Vec3& p_ct, const std::vector<eval::KeyframeView>& views,
            const Trajectory& ct_from_cam, bool true_depth, Vec3* p_map, int* count) {
  Vec3 sum = Vec3::Zero();
  double weight = 0;
  *count = 0;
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
    const double z = true_depth ? p_cam.z() : d;
    const Vec3 local(z * (u - c.cx()) / c.fx(), z * (w - c.cy()) / c.fy(), z);
    const double wd = 1.0 / (static_cast<double>(d) * d);
    sum += wd * (v.world_from_cam * local);
    weight += wd;
    ++*count;
  }
  if (*count == 0) return false;
  *p_map = sum / weight;
  return true;
}

}  // namespace

FiducialScale MeasureFiducialScale(const std::string& run_dir,
                                   const std::vector<Fiducial>& fiducials,
                                   const Trajectory& ct_from_cam) {
  const std::vector<eval::KeyframeView> views =
      eval::ReadKeyframeViews(run_dir + "/keyframes", run_dir + "/masks");
  FiducialScale out;
  std::vector<double> ratios;
  double sum_err = 0, sum_true_depth = 0;
  for (const Fiducial& f : fiducials) {
    FiducialPair p;
    p.id = f.id;
    p.true_mm = f.distance_mm;
    Vec3 a, b, at, bt;
    int unused = 0;
    const bool ha = Locate(f.a_ct, views, ct_from_cam, false, &a, &p.views_a);
    const bool hb = Locate(f.b_ct, views, ct_from_cam, false, &b, &p.views_b);
    if (ha && hb) {
      Locate(f.a_ct, views, ct_from_cam, true, &at, &unused);
      Locate(f.b_ct, views, ct_from_cam, true, &bt, &unused);
      p.estimated_mm = (a - b).norm();
      p.estimated_true_depth_mm = (at - bt).norm();
      const double r = p.estimated_mm / p.true_mm;
      ratios.push_back(r);
      sum_err += std::abs(r - 1.0);
      sum_true_depth += p.estimated_true_depth_mm / p.true_mm;
    }
    out.pairs.push_back(p);
  }
  out.measured = static_cast<int>(ratios.size());
  if (out.measured > 0) {
    double sum = 0;
    for (double r : ratios) sum += r;
    out.mean_ratio = sum / out.measured;
    out.mean_abs_error_pct = 100.0 * sum_err / out.measured;
    out.mean_ratio_true_depth = sum_true_depth / out.measured;
  }
  if (out.measured > 1) {
    double ss = 0;
    for (double r : ratios) ss += (r - out.mean_ratio) * (r - out.mean_ratio);
    out.ratio_sd = std::sqrt(ss / (out.measured - 1));
    out.ratio_standard_error = out.ratio_sd / std::sqrt(static_cast<double>(out.measured));
  }
  return out;
}

}  // namespace perseus::pipeline

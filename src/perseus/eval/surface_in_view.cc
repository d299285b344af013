#include "perseus/eval/surface_in_view.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include "perseus/registration/point_index.h"
#include "perseus/util/check.h"

namespace perseus::eval {

bool SurfaceInViewOptions::Check() const {
  return depth_tolerance >= 0 && zbuffer_resolution > 0 && zbuffer_resolution <= 1 &&
         min_depth_mm > 0 && spacing_mm >= 0;
}

double MedianPointSpacing(const PointCloud& cloud, int samples) {
  if (cloud.size() < 2 || samples < 1) return 0.0;
  const PointIndex index(cloud.points);
  const size_t step = std::max<size_t>(1, cloud.size() / static_cast<size_t>(samples));
  std::vector<float> d;
  std::vector<uint32_t> nn;
  std::vector<float> d2;
  for (size_t i = 0; i < cloud.size(); i += step) {
    index.KNearest(cloud.points[i], 2, &nn, &d2);
    if (d2.size() == 2) d.push_back(std::sqrt(d2[1]));
  }
  if (d.empty()) return 0.0;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

namespace {

// One view: marks in `seen` the CT points it sees.
void MarkInView(const PointCloud& ct, const CameraView& view, double spacing,
                const SurfaceInViewOptions& o, std::vector<uint8_t>* seen) {
  const PinholeCamera& c = view.camera;
  const double s = o.zbuffer_resolution;
  const int w = std::max(1, static_cast<int>(std::lround(c.width() * s)));
  const int h = std::max(1, static_cast<int>(std::lround(c.height() * s)));
  const double fx = c.fx() * s, fy = c.fy() * s, cx = (c.cx() + 0.5) * s - 0.5,
               cy = (c.cy() + 0.5) * s - 0.5;
  const SE3 cam_from_ct = view.ct_from_cam.Inverse();
  const bool with_normals = ct.normals.size() == ct.size();
  const size_t n = ct.size();
  std::vector<Vec3> p_cam(n), n_cam(n, Vec3::Zero());
  std::vector<float> zbuf(static_cast<size_t>(w) * h, std::numeric_limits<float>::infinity());
  // Each point is a small disc of the surface (a surfel) of radius `surfel` mm: facing the camera
  // without normals; with them, in its tangent plane, so that a surface seen at a grazing angle
  // recedes across its disc and an edge-on one covers almost nothing. The depth at pixel (x, y) of
  // point i's surfel, or NaN where the pixel's ray misses it.
  auto depth_at = [&](size_t i, int x, int y, double surfel) {
    const Vec3& p = p_cam[i];
    if (!with_normals) return p.z();
    const Vec3 ray((x - cx) / fx, (y - cy) / fy, 1.0);
    const double cos = n_cam[i].dot(ray);
    if (std::abs(cos) < 1e-6) return std::numeric_limits<double>::quiet_NaN();
    const double d = n_cam[i].dot(p) / cos;
    return (d * ray - p).norm() <= surfel ? d : std::numeric_limits<double>::quiet_NaN();
  };
  // Its radius: enough to close the gaps between neighbouring points (at most spacing / √2 from a
  // point of a square grid), and half a pixel's diagonal more for the rounding of pixel centres.
  auto surfel_mm = [&](double z) { return 0.75 * (spacing + z / std::min(fx, fy)); };
  const double focal = std::max(fx, fy);
  constexpr int kMaxRadius = 24;
  auto pixel_of = [&](size_t i, int* ui, int* vi) {
    const Vec3& p = p_cam[i];
    *ui = static_cast<int>(std::lround(fx * p.x() / p.z() + cx));
    *vi = static_cast<int>(std::lround(fy * p.y() / p.z() + cy));
  };
  for (size_t i = 0; i < n; ++i) {
    p_cam[i] = cam_from_ct * ct.points[i].cast<double>();
    if (p_cam[i].z() < o.min_depth_mm) continue;
    if (with_normals) n_cam[i] = cam_from_ct.rotation() * ct.normals[i].cast<double>();
    const double surfel = surfel_mm(p_cam[i].z());
    const int r = std::min(kMaxRadius, static_cast<int>(std::ceil(surfel * focal / p_cam[i].z())));
    int ui, vi;
    pixel_of(i, &ui, &vi);
    if (ui + r < 0 || vi + r < 0 || ui - r >= w || vi - r >= h) continue;
    for (int y = std::max(0, vi - r); y <= std::min(h - 1, vi + r); ++y) {
      for (int x = std::max(0, ui - r); x <= std::min(w - 1, ui + r); ++x) {
        if ((x - ui) * (x - ui) + (y - vi) * (y - vi) > r * r) continue;
        const double d = depth_at(i, x, y, surfel);
        if (!(d > 0)) continue;
        float& b = zbuf[static_cast<size_t>(y) * w + x];
        b = std::min(b, static_cast<float>(d));
      }
    }
  }
  for (size_t i = 0; i < n; ++i) {
    if (p_cam[i].z() < o.min_depth_mm) continue;
    int ui, vi;
    pixel_of(i, &ui, &vi);
    if (ui < 0 || vi < 0 || ui >= w || vi >= h) continue;
    const double nearest = zbuf[static_cast<size_t>(vi) * w + ui];
    // Its own surface at the pixel's centre, which at a grazing angle may lie well beyond its
    // surfel (one pixel then spans millimetres of depth along the surface).
    const double own = depth_at(i, ui, vi, std::numeric_limits<double>::infinity());
    const double z =
        own > 0 ? std::clamp(own, 0.5 * p_cam[i].z(), 2.0 * p_cam[i].z()) : p_cam[i].z();
    if (z <= nearest * (1.0 + o.depth_tolerance) + spacing) (*seen)[i] = 1;
  }
}

}  // namespace

std::vector<uint8_t> CtPointsInView(const PointCloud& ct, const std::vector<CameraView>& views,
                                    const SurfaceInViewOptions& options) {
  PERSEUS_CHECK(options.Check(), "surface in view: invalid options");
  const double spacing = options.spacing_mm > 0 ? options.spacing_mm : MedianPointSpacing(ct);
  tbb::combinable<std::vector<uint8_t>> seen([&] { return std::vector<uint8_t>(ct.size(), 0); });
  tbb::parallel_for(tbb::blocked_range<size_t>(0, views.size(), 1),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t k = r.begin(); k != r.end(); ++k)
                        MarkInView(ct, views[k], spacing, options, &seen.local());
                    });
  std::vector<uint8_t> out(ct.size(), 0);
  seen.combine_each([&](const std::vector<uint8_t>& s) {
    for (size_t i = 0; i < s.size(); ++i) out[i] |= s[i];
  });
  return out;
}

}  // namespace perseus::eval

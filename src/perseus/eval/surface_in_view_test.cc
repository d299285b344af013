#include "perseus/eval/surface_in_view.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "perseus/eval/surface_metrics.h"
#include "perseus/util/check.h"

namespace perseus::eval {
namespace {

// A square grid on the plane z = z0 over [x0, x1] × [y0, y1] mm, its points at the centres of
// cells of the given spacing (none on the borders, where the tests' views end).
PointCloud Plane(double x0, double x1, double y0, double y1, double z0, double spacing) {
  PointCloud c;
  for (double x = x0 + spacing / 2; x < x1; x += spacing)
    for (double y = y0 + spacing / 2; y < y1; y += spacing)
      c.points.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z0));
  return c;
}

// 96 × 96, 90° field of view: at depth z it sees |x|, |y| < z.
CameraView Camera(const Vec3& position) {
  return {PinholeCamera(96, 96, 48, 48, 47.5, 47.5), SE3(Eigen::Quaterniond::Identity(), position)};
}

size_t Count(const std::vector<uint8_t>& v, size_t begin, size_t end) {
  size_t n = 0;
  for (size_t i = begin; i < end; ++i) n += v[i];
  return n;
}

TEST(SurfaceInView, DefaultOptionsAreValid) { EXPECT_TRUE(SurfaceInViewOptions().Check()); }

TEST(SurfaceInView, MedianSpacingOfAGrid) {
  EXPECT_NEAR(MedianPointSpacing(Plane(0, 10, 0, 10, 0, 0.25)), 0.25, 1e-5);
  EXPECT_EQ(MedianPointSpacing(PointCloud()), 0.0);
}

TEST(SurfaceInView, APlaneSeenThroughTheFieldOfView) {
  // A 40 × 40 mm plane 10 mm in front of the camera, which sees the central 20 × 20 mm of it.
  const PointCloud ct = Plane(-20, 20, -20, 20, 10, 0.25);
  const std::vector<uint8_t> seen = CtPointsInView(ct, {Camera(Vec3::Zero())});
  ASSERT_EQ(seen.size(), ct.size());
  for (size_t i = 0; i < ct.size(); ++i) {
    const Eigen::Vector3f& p = ct.points[i];
    const bool inside = std::abs(p.x()) < 10 && std::abs(p.y()) < 10;
    EXPECT_EQ(seen[i], inside ? 1 : 0) << p.transpose();
  }
  EXPECT_NEAR(Count(seen, 0, seen.size()) / static_cast<double>(ct.size()), 0.25, 1e-9);
}

TEST(SurfaceInView, NearerSurfaceHidesWhatIsBehindIt) {
  // A 4 × 4 mm patch at 5 mm hides the central 8 × 8 mm of the plane at 10 mm.
  PointCloud ct = Plane(-20, 20, -20, 20, 10, 0.25);
  const size_t far = ct.size();
  ct.Append(Plane(-2, 2, -2, 2, 5, 0.25));
  const std::vector<uint8_t> seen = CtPointsInView(ct, {Camera(Vec3::Zero())});
  EXPECT_EQ(Count(seen, far, ct.size()), ct.size() - far);  // the patch itself is in view
  size_t hidden_seen = 0, hidden = 0;
  for (size_t i = 0; i < far; ++i) {
    const Eigen::Vector3f& p = ct.points[i];
    if (std::abs(p.x()) < 3.5 && std::abs(p.y()) < 3.5) {
      ++hidden;
      hidden_seen += seen[i];
    }
  }
  EXPECT_GT(hidden, 100u);
  EXPECT_EQ(hidden_seen, 0u);
  // In view: the 20 × 20 mm window less the 8 × 8 mm shadow, which the patch's discs widen by
  // their radius (2 z-buffer pixels, 0.4 mm at 5 mm; 0.8 mm at the plane).
  const double share = Count(seen, 0, far) / static_cast<double>(far);
  EXPECT_LE(share, (400.0 - 8.0 * 8.0) / 1600.0);
  EXPECT_GE(share, (400.0 - 9.6 * 9.6) / 1600.0);
}

TEST(SurfaceInView, ATubeSeenFromInsideAlongItsAxis) {
  // The wall of a tube of radius 5 mm from 2 to 40 mm ahead of the camera, which looks down its
  // axis: nothing hides any of the wall, most of which is seen at a grazing angle (the wall 40 mm
  // away at 7° from the line of sight). With its normals every point in the field of view is in
  // view; discs facing the camera, 0.5 mm wide at 20 mm, would hide the wall farther on behind
  // the nearer wall's discs.
  PointCloud tube;
  const double radius = 5, spacing = 0.25;
  const int around = static_cast<int>(std::round(2 * M_PI * radius / spacing));
  for (double z = 2; z < 40; z += spacing) {
    for (int k = 0; k < around; ++k) {
      const double a = 2 * M_PI * (k + 0.5) / around;
      tube.points.emplace_back(radius * std::cos(a), radius * std::sin(a), z);
      tube.normals.emplace_back(-std::cos(a), -std::sin(a), 0);
    }
  }
  const std::vector<uint8_t> seen = CtPointsInView(tube, {Camera(Vec3::Zero())});
  size_t in_fov = 0, in_fov_seen = 0, outside_seen = 0;
  for (size_t i = 0; i < tube.size(); ++i) {
    const Eigen::Vector3f& p = tube.points[i];
    const bool inside = std::abs(p.x()) < 0.98 * p.z() && std::abs(p.y()) < 0.98 * p.z();
    const bool outside = std::abs(p.x()) > 1.02 * p.z() || std::abs(p.y()) > 1.02 * p.z();
    in_fov += inside;
    in_fov_seen += inside && seen[i];
    outside_seen += outside && seen[i];
  }
  EXPECT_GT(in_fov, tube.size() / 2);
  EXPECT_GE(in_fov_seen, 0.999 * in_fov);
  EXPECT_EQ(outside_seen, 0u);
}

TEST(SurfaceInView, ViewsAddUpAndNothingBehindTheCameraCounts) {
  const PointCloud ct = Plane(-20, 20, -20, 20, 10, 0.25);
  // Two cameras side by side see two disjoint 20 × 20 mm windows.
  const std::vector<uint8_t> two =
      CtPointsInView(ct, {Camera(Vec3(-10, 0, 0)), Camera(Vec3(10, 0, 0))});
  EXPECT_NEAR(Count(two, 0, two.size()) / static_cast<double>(ct.size()), 0.5, 1e-9);
  // A camera past the plane, looking away from it, sees none of it.
  const std::vector<uint8_t> behind = CtPointsInView(ct, {Camera(Vec3(0, 0, 11))});
  EXPECT_EQ(Count(behind, 0, behind.size()), 0u);
  EXPECT_TRUE(CtPointsInView(ct, {}) == std::vector<uint8_t>(ct.size(), 0));
}

TEST(SurfaceInView, CoveredFlagsMatchTheCoverage) {
  const PointCloud ct = Plane(0, 20, 0, 20, 0, 0.25);
  const PointCloud rec = Plane(0, 10, 0, 20, 0.2, 0.5);
  std::vector<uint8_t> covered;
  const SurfaceMetrics m = ComputeSurfaceMetrics(rec, ct, {}, nullptr, "map", &covered);
  ASSERT_EQ(covered.size(), ct.size());
  EXPECT_NEAR(Count(covered, 0, covered.size()) / static_cast<double>(ct.size()), m.coverage,
              1e-12);
  for (size_t i = 0; i < ct.size(); ++i)
    if (ct.points[i].x() < 9) {
      EXPECT_EQ(covered[i], 1);
    }
}

TEST(SurfaceInView, InvalidOptionsAreRejected) {
  SurfaceInViewOptions o;
  o.zbuffer_resolution = 0;
  EXPECT_THROW(CtPointsInView(Plane(0, 1, 0, 1, 1, 0.25), {}, o), InputError);
}

}  // namespace
}  // namespace perseus::eval

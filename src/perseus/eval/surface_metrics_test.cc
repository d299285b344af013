#include "perseus/eval/surface_metrics.h"

#include <gtest/gtest.h>

#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus::eval {
namespace {

// A grid on the plane z = z0 over [x0, x1) × [0, 20) mm with the given spacing.
PointCloud Grid(double x0, double x1, double spacing, float z0, bool normals = false) {
  PointCloud c;
  for (int i = 0; x0 + i * spacing < x1 - 1e-9; ++i) {
    for (int j = 0; j * spacing < 20 - 1e-9; ++j) {
      c.points.emplace_back(static_cast<float>(x0 + i * spacing), static_cast<float>(j * spacing),
                            z0);
      if (normals) c.normals.emplace_back(0, 0, 1);
    }
  }
  return c;
}

TEST(SurfaceMetrics, DefaultOptionsAreValid) { EXPECT_TRUE(SurfaceMetricsOptions().Check()); }

TEST(SurfaceMetrics, HalfMillimetreOffsetFromAPlane) {
  const PointCloud ct = Grid(0, 20, 0.1, 0.0f);
  // Every reconstructed point lies exactly 0.5 mm above a CT point.
  const PointCloud rec = Grid(0, 20, 0.5, 0.5f);
  std::vector<float> d;
  const SurfaceMetrics m = ComputeSurfaceMetrics(rec, ct, {}, &d);
  EXPECT_NEAR(m.median_mm, 0.5, 1e-6);
  EXPECT_NEAR(m.chamfer_mm, 0.5, 1e-6);
  EXPECT_NEAR(m.hausdorff_mm, 0.5, 1e-6);
  EXPECT_EQ(m.num_points, rec.size());
  EXPECT_EQ(m.num_ct_points, ct.size());
  ASSERT_EQ(d.size(), rec.size());
  for (float x : d) EXPECT_NEAR(x, 0.5f, 1e-6f);
  EXPECT_TRUE(m.warnings.empty());
}

TEST(SurfaceMetrics, PointToPlaneRemovesTheCtSamplingError) {
  // Points 0.5 mm above the plane but between CT samples: point-to-point over-estimates by up to
  // half the CT spacing, point-to-plane with CT normals gives exactly 0.5.
  Rng rng = testing::TestRng();
  const PointCloud ct = Grid(0, 20, 0.25, 0.0f, /*normals=*/true);
  PointCloud rec;
  for (int i = 0; i < 5000; ++i)
    rec.points.emplace_back(rng.Uniform(1, 19), rng.Uniform(1, 19), 0.5f);
  const SurfaceMetrics p2p = ComputeSurfaceMetrics(rec, ct);
  EXPECT_GT(p2p.chamfer_mm, 0.5);
  EXPECT_LT(p2p.hausdorff_mm, std::sqrt(0.25 + 2 * 0.125 * 0.125) + 1e-5);
  SurfaceMetricsOptions options;
  options.point_to_plane = true;
  const SurfaceMetrics p2l = ComputeSurfaceMetrics(rec, ct, options);
  EXPECT_TRUE(p2l.point_to_plane);
  EXPECT_NEAR(p2l.median_mm, 0.5, 1e-6);
  EXPECT_NEAR(p2l.chamfer_mm, 0.5, 1e-6);
  EXPECT_NEAR(p2l.hausdorff_mm, 0.5, 1e-6);
}

TEST(SurfaceMetrics, CoverageOfAHalfCoveredSurface) {
  // The CT has two patches 30 mm apart; the reconstruction covers one of them, 0.5 mm off.
  PointCloud ct = Grid(0, 20, 0.2, 0.0f);
  ct.Append(Grid(50, 70, 0.2, 0.0f));
  const PointCloud rec = Grid(0, 20, 0.2, 0.5f);
  const SurfaceMetrics m = ComputeSurfaceMetrics(rec, ct);
  EXPECT_DOUBLE_EQ(m.coverage, 0.5);
  EXPECT_NEAR(m.chamfer_mm, 0.5, 1e-6);

  // Half of one plane, with a threshold below the sampling so the border does not spill over.
  const PointCloud plane = Grid(0, 20, 0.2, 0.0f);
  const PointCloud half = Grid(0, 10, 0.2, 0.0f);
  SurfaceMetricsOptions options;
  options.coverage_threshold_mm = 0.1;
  EXPECT_DOUBLE_EQ(ComputeSurfaceMetrics(half, plane, options).coverage, 0.5);
  // The threshold is an option: at 1 mm the border strip of 1 mm is covered too.
  const double c1 = ComputeSurfaceMetrics(half, plane).coverage;
  EXPECT_NEAR(c1, 0.5 + 1.0 / 20.0, 0.011);
}

TEST(SurfaceMetrics, UnitsOffByAThousandWarn) {
  const PointCloud ct = Grid(0, 20, 0.5, 0.0f);
  PointCloud rec_m = Grid(0, 20, 0.5, 0.0005f);
  for (auto& p : rec_m.points) p /= 1000.0f;  // metres instead of millimetres
  const SurfaceMetrics m = ComputeSurfaceMetrics(rec_m, ct);
  ASSERT_FALSE(m.warnings.empty());
  EXPECT_NE(m.warnings[0].find("scale looks wrong"), std::string::npos) << m.warnings[0];
  EXPECT_NE(m.warnings[0].find("1e+03 times smaller"), std::string::npos) << m.warnings[0];
  EXPECT_TRUE(CheckScalesAgree(ct, "a", ct, "b", 5.0).empty());
}

TEST(SurfaceMetrics, EmptyCloudsAreInputErrors) {
  const PointCloud ct = Grid(0, 20, 0.5, 0.0f);
  try {
    ComputeSurfaceMetrics(PointCloud(), ct, {}, nullptr, "map");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("map: the cloud is empty"), std::string::npos);
  }
  EXPECT_THROW(ComputeSurfaceMetrics(ct, PointCloud()), InputError);
}

TEST(SurfaceMetrics, DisjointCloudsWarnOfNoOverlap) {
  const PointCloud ct = Grid(0, 20, 0.5, 0.0f);
  const PointCloud rec = Grid(0, 20, 0.5, 40.0f);
  const SurfaceMetrics m = ComputeSurfaceMetrics(rec, ct);
  EXPECT_EQ(m.coverage, 0.0);
  EXPECT_NEAR(m.median_mm, 40.0, 1e-4);
  ASSERT_FALSE(m.warnings.empty());
  EXPECT_NE(m.warnings.back().find("do not overlap"), std::string::npos);
}

}  // namespace
}  // namespace perseus::eval

#include "perseus/registration/icp.h"

#include <cmath>

#include <gtest/gtest.h>

#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus {
namespace {

// A bumpy, bent tube section (an airway-like surface, mm) with no symmetry that ICP could slide
// along: random points at angle a and height z.
Eigen::Vector3f TubePoint(double a, double z) {
  const double r =
      8.0 + 1.2 * std::sin(3 * a + 0.3 * z) + 0.8 * std::cos(a - 0.5) * std::sin(z / 4);
  const double bend = 0.01 * z * z;
  return Eigen::Vector3f(r * std::cos(a) + bend, r * std::sin(a), z);
}

PointCloud Tube(Rng& rng, int n) {
  PointCloud c;
  for (int i = 0; i < n; ++i)
    c.points.push_back(TubePoint(rng.Uniform(0, 2 * M_PI), rng.Uniform(0, 40)));
  return c;
}

PointCloud Transformed(const Sim3& T, const PointCloud& c) {
  PointCloud out;
  for (const auto& p : c.points) out.points.push_back((T * p.cast<double>()).cast<float>());
  return out;
}

// The known similarity of the issue: scale 0.8, 20° about a tilted axis, 10 mm.
const Sim3 kTruth(0.8,
                  Eigen::Quaterniond(Eigen::AngleAxisd(20 * M_PI / 180,
                                                       Vec3(1, 2, 3).normalized())),
                  Vec3(6, -8, 0).normalized() * 10.0);

// A rough initial alignment (as from a manual initialisation): 5% scale, 4° and 3 mm off.
Sim3 RoughStart() {
  const Sim3 err(1.05,
                 Eigen::Quaterniond(Eigen::AngleAxisd(4 * M_PI / 180, Vec3(0, 1, 1).normalized())),
                 Vec3(2, -2, 1));
  return err * kTruth;
}

void ExpectNear(const Sim3& a, const Sim3& b, double tol_scale, double tol_rad, double tol_mm) {
  EXPECT_NEAR(a.scale(), b.scale(), tol_scale);
  EXPECT_LT(a.rotation().angularDistance(b.rotation()), tol_rad);
  EXPECT_LT((a.translation() - b.translation()).norm(), tol_mm);
}

TEST(Icp, DefaultOptionsAreValid) { EXPECT_TRUE(IcpOptions().Check()); }

TEST(Icp, RecoversKnownSimilarityOnSamePoints) {
  Rng rng = testing::TestRng();
  const PointCloud source = Tube(rng, 20000);
  const PointCloud target = Transformed(kTruth, source);
  const IcpResult r = AlignIcp(source, target, RoughStart());
  ASSERT_TRUE(r.IsUsable());
  ExpectNear(r.target_from_source, kTruth, 1e-3, 1e-3, 1e-3);
  EXPECT_LT(r.rmse, 1e-3);
  EXPECT_GT(r.fitness, 0.99);
}

TEST(Icp, RecoversKnownSimilarityOnIndependentSamples) {
  // The target is a different, denser sampling of the surface (like a CT against a
  // reconstruction): point-to-point alone is biased by the sampling, point-to-plane removes it.
  Rng rng = testing::TestRng();
  const PointCloud source = Tube(rng, 20000);
  const PointCloud target = Transformed(kTruth, Tube(rng, 200000));
  IcpOptions options;
  options.final_correspondence_distance = 1.0;
  const IcpResult r = AlignIcp(source, target, RoughStart(), options);
  ASSERT_TRUE(r.IsUsable());
  ExpectNear(r.target_from_source, kTruth, 1e-3, 1e-3, 0.05);
}

TEST(Icp, RigidModeKeepsTheInitialScale) {
  Rng rng = testing::TestRng();
  const PointCloud source = Tube(rng, 10000);
  const Sim3 truth(2.0, Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Vec3::UnitZ())), Vec3(1, 2, 3));
  const PointCloud target = Transformed(truth, source);
  IcpOptions options;
  options.with_scale = false;
  const Sim3 start(2.0, Eigen::Quaterniond::Identity(), Vec3(1.5, 1.5, 3.5));
  const IcpResult r = AlignIcp(source, target, start, options);
  ASSERT_TRUE(r.IsUsable());
  EXPECT_DOUBLE_EQ(r.target_from_source.scale(), 2.0);
  ExpectNear(r.target_from_source, truth, 1e-9, 1e-4, 1e-3);
}

TEST(Icp, FarOffStartIsReportedUnusable) {
  Rng rng = testing::TestRng();
  const PointCloud source = Tube(rng, 5000);
  const PointCloud target = Transformed(kTruth, source);
  const Sim3 start(1.0, Eigen::Quaterniond::Identity(), Vec3(500, 0, 0));
  const IcpResult r = AlignIcp(source, target, start);
  EXPECT_FALSE(r.IsUsable());
}

TEST(Icp, ScaleStaysWithinItsLimit) {
  // A small patch of the tube against the whole tube, started 10% too large: ICP may rescale, but
  // never beyond max_scale_change of the start.
  Rng rng = testing::TestRng();
  PointCloud patch;
  for (int i = 0; i < 3000; ++i)
    patch.points.push_back(TubePoint(rng.Uniform(0, 1.0), rng.Uniform(0, 8)));
  const PointCloud target = Tube(rng, 50000);
  IcpOptions options;
  options.max_scale_change = 1.05;
  const Sim3 start(1.1, Eigen::Quaterniond::Identity(), Vec3::Zero());
  const IcpResult r = AlignIcp(patch, target, start, options);
  EXPECT_GE(r.target_from_source.scale(), 1.1 / 1.05 - 1e-9);
  EXPECT_LE(r.target_from_source.scale(), 1.1 * 1.05 + 1e-9);
  IcpOptions bad;
  bad.max_scale_change = 0.5;
  EXPECT_FALSE(bad.Check());
}

TEST(Icp, EmptyCloudIsAnInputError) {
  PointCloud empty, one;
  one.points.emplace_back(0, 0, 0);
  EXPECT_THROW(AlignIcp(empty, one, Sim3()), InputError);
  EXPECT_THROW(AlignIcp(one, empty, Sim3()), InputError);
}

}  // namespace
}  // namespace perseus

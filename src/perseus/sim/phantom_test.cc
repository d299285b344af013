#include "perseus/sim/phantom.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "perseus/sim/camera_path.h"
#include "perseus/sim/surface_index.h"
#include "perseus/util/check.h"

namespace perseus::sim {
namespace {

TEST(PhantomOptions, DefaultsAreValid) { EXPECT_TRUE(PhantomOptions().Check()); }

TEST(Phantom, ParsesKinds) {
  EXPECT_EQ(ParsePhantomKind("cao"), PhantomKind::kCao);
  EXPECT_EQ(ParsePhantomKind("bph"), PhantomKind::kBph);
  EXPECT_THROW(ParsePhantomKind("liver"), InputError);
}

double MedianEdge(const Phantom& ph) {
  std::vector<double> e;
  for (size_t i = 0; i < ph.triangles.size(); i += 13) {
    const auto& t = ph.triangles[i];
    for (int k = 0; k < 3; ++k)
      e.push_back((ph.vertices[t[k]] - ph.vertices[t[(k + 1) % 3]]).norm());
  }
  std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
  return e[e.size() / 2];
}

TEST(Phantom, CaoHasTracheaDimensionsAndAHalfBlockingTumour) {
  const Phantom ph = MakeCaoPhantom(3, 0.5);
  EXPECT_GE(ph.parameters.at("inner_radius_mm"), 8.0);
  EXPECT_LE(ph.parameters.at("inner_radius_mm"), 10.0);
  EXPECT_GE(ph.parameters.at("length_mm"), 80.0);
  EXPECT_LE(ph.parameters.at("length_mm"), 100.0);
  EXPECT_NEAR(ph.parameters.at("tumour_blocked_fraction"), 0.5, 0.06);
  EXPECT_EQ(ph.vertices.size(), ph.normals.size());
  EXPECT_EQ(ph.triangles.size(), ph.triangle_labels.size());
  const std::set<uint8_t> labels(ph.triangle_labels.begin(), ph.triangle_labels.end());
  EXPECT_EQ(labels, (std::set<uint8_t>{0, 1}));
  EXPECT_LT(MedianEdge(ph), 0.5 * 1.3);
  // Normals point into the lumen: towards the path.
  const PathSample mid = ph.PathAt(0.3 * ph.path_length_mm());
  int inward = 0, total = 0;
  for (size_t i = 0; i < ph.vertices.size(); i += 7) {
    const Eigen::Vector3d v = ph.vertices[i].cast<double>();
    if (std::abs((v - mid.position).dot(mid.tangent)) > 2) continue;
    ++total;
    if (ph.normals[i].cast<double>().dot(mid.position - v) > 0) ++inward;
  }
  ASSERT_GT(total, 10);
  EXPECT_GT(inward, 0.95 * total);
}

TEST(Phantom, DefaultMeshIsDenseEnoughForACtSurface) {
  const Phantom ph = MakeCaoPhantom(1);
  EXPECT_LT(MedianEdge(ph), 0.3);
}

TEST(Phantom, SeedsGiveDifferentPhantomsOfTheSameKind) {
  const Phantom a = MakeCaoPhantom(1, 0.8), b = MakeCaoPhantom(2, 0.8), c = MakeCaoPhantom(1, 0.8);
  EXPECT_NE(a.parameters.at("inner_radius_mm"), b.parameters.at("inner_radius_mm"));
  EXPECT_EQ(a.parameters, c.parameters);
  ASSERT_EQ(a.vertices.size(), c.vertices.size());
  EXPECT_EQ(a.vertices[1234], c.vertices[1234]);
}

TEST(Phantom, BphHasLateralAndMedianLobesOnTheRightSides) {
  const Phantom ph = MakeBphPhantom(5, 0.5);
  const std::set<uint8_t> labels(ph.vertex_labels.begin(), ph.vertex_labels.end());
  EXPECT_EQ(labels, (std::set<uint8_t>{0, 1, 2, 3}));
  Eigen::Vector3d mean[4];  // Eigen does not zero-initialise: set below
  for (Eigen::Vector3d& m : mean) m.setZero();
  int count[4] = {};
  for (size_t i = 0; i < ph.vertices.size(); ++i) {
    mean[ph.vertex_labels[i]] += ph.vertices[i].cast<double>();
    ++count[ph.vertex_labels[i]];
  }
  for (int l = 1; l < 4; ++l) mean[l] /= count[l];
  EXPECT_GT(mean[1].x(), mean[2].x() + 3.0);  // left lobe (label 1) towards +x
  EXPECT_LT(mean[3].y(), mean[1].y());        // median lobe posterior (-y)
  EXPECT_GT(mean[3].z(), mean[1].z());        // ... at the bladder neck, beyond the lateral lobes
  // The urethra is a slit: much narrower laterally than anterior-posteriorly.
  EXPECT_LT(ph.parameters.at("slit_half_width_mm"), 0.5 * ph.parameters.at("slit_half_height_mm"));
}

TEST(Phantom, PathKeepsClearOfTheWall) {
  for (const Phantom& ph : {MakeCaoPhantom(4, 0.6), MakeBphPhantom(4, 0.6)}) {
    const SurfaceIndex surface(ph.vertices, ph.triangles);
    for (double s = ph.explore_start_mm; s <= ph.explore_end_mm; s += 1.0) {
      EXPECT_GT(WallClearance(ph, surface, ph.PathAt(s).position), 1.5)
          << PhantomKindName(ph.kind) << " s " << s;
    }
  }
}

// Seeds whose median lobe fills the bladder neck over the path: the exploration ends before
// it, and a trajectory is found (it used to fail with "could not keep 1 mm from the wall").
TEST(Phantom, ExplorationEndsBeforeALumenThatClosesOverThePath) {
  for (uint64_t seed : {2, 4, 4300}) {
    const Phantom ph = MakeBphPhantom(seed);
    const SurfaceIndex surface(ph.vertices, ph.triangles);
    EXPECT_GT(ph.explore_end_mm - ph.explore_start_mm, 20.0) << "seed " << seed;
    for (double s = ph.explore_start_mm; s <= ph.explore_end_mm; s += 0.25) {
      ASSERT_GE(WallClearance(ph, surface, ph.PathAt(s).position), 1.0) << "seed " << seed;
    }
    ExplorationOptions o;
    o.duration_s = 20;
    o.seed = seed;
    EXPECT_NO_THROW(MakeExplorationPath(ph, surface, o)) << "seed " << seed;
  }
}

TEST(CameraPath, ExploresSmoothlyAtEndoscopeSpeedsWithoutTouchingTheWall) {
  const Phantom ph = MakeCaoPhantom(2, 0.6);
  const SurfaceIndex surface(ph.vertices, ph.triangles);
  ExplorationOptions o;
  o.duration_s = 12;
  o.seed = 9;
  const CameraPath path = MakeExplorationPath(ph, surface, o);
  EXPECT_GE(path.min_clearance_mm(), o.min_clearance_mm);
  double max_speed = 0, max_jump = 0, max_rot_rate = 0, back = 0;
  const double dt = 1.0 / 30;
  for (double t = dt; t <= o.duration_s; t += dt) {
    const SE3 a = path.At(t - dt), b = path.At(t);
    const Eigen::Vector3d v = (b.translation() - a.translation()) / dt;
    max_speed = std::max(max_speed, v.norm());
    max_rot_rate = std::max(max_rot_rate, (a.Inverse() * b).RotationAngle() / dt);
    if (v.dot(b.rotation_matrix().col(2)) < -0.5) back += dt;
    if (t > 2 * dt) {
      const Eigen::Vector3d v0 = (a.translation() - path.At(t - 2 * dt).translation()) / dt;
      max_jump = std::max(max_jump, (v - v0).norm());
    }
  }
  EXPECT_LT(max_speed, 12.0);    // mm/s
  EXPECT_LT(max_rot_rate, 1.2);  // rad/s
  EXPECT_LT(max_jump, 1.0);      // mm/s change per frame: smooth
  const double travelled = (path.At(o.duration_s).translation() - path.At(0).translation()).norm();
  EXPECT_GT(travelled, 5.0);
  EXPECT_GT(back, 0.3);  // pulls back at least once
}

TEST(SurfaceIndex, ClosestPointOnTriangleCoversAllRegions) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_TRUE(
      ClosestPointOnTriangle({0.2, 0.2, 1}, a, b, c).isApprox(Eigen::Vector3d(0.2, 0.2, 0)));
  EXPECT_TRUE(ClosestPointOnTriangle({-1, -1, 0}, a, b, c).isApprox(a));
  EXPECT_TRUE(ClosestPointOnTriangle({2, -1, 0}, a, b, c).isApprox(b));
  EXPECT_TRUE(ClosestPointOnTriangle({0.5, -1, 3}, a, b, c).isApprox(Eigen::Vector3d(0.5, 0, 0)));
  EXPECT_TRUE(ClosestPointOnTriangle({1, 1, 0}, a, b, c).isApprox(Eigen::Vector3d(0.5, 0.5, 0)));
}

}  // namespace
}  // namespace perseus::sim

#include "perseus/registration/point_index.h"

#include <gtest/gtest.h>

#include "perseus/util/testing.h"

namespace perseus {
namespace {

TEST(PointIndex, NearestMatchesBruteForce) {
  Rng rng = testing::TestRng();
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 2000; ++i) pts.push_back(rng.NormalVector<3>(10.0).cast<float>());
  const PointIndex index(pts);
  for (int q = 0; q < 200; ++q) {
    const Eigen::Vector3f query = rng.NormalVector<3>(12.0).cast<float>();
    uint32_t best = 0;
    for (uint32_t i = 1; i < pts.size(); ++i) {
      if ((pts[i] - query).squaredNorm() < (pts[best] - query).squaredNorm()) best = i;
    }
    uint32_t found;
    float d2;
    ASSERT_TRUE(index.Nearest(query, &found, &d2));
    EXPECT_EQ(found, best);
    EXPECT_NEAR(d2, (pts[best] - query).squaredNorm(), 1e-3f);
    const float d = std::sqrt(d2);
    EXPECT_EQ(index.AnyWithin(query, d * 1.001f), true);
    EXPECT_EQ(index.AnyWithin(query, d * 0.999f), false);
    EXPECT_FALSE(index.Nearest(query, &found, &d2, d * 0.999f));
    EXPECT_TRUE(index.Nearest(query, &found, &d2, d * 1.001f));
  }
}

TEST(PointIndex, EmptyFindsNothing) {
  const PointIndex index({});
  uint32_t i;
  float d2;
  EXPECT_FALSE(index.Nearest(Eigen::Vector3f::Zero(), &i, &d2));
  EXPECT_FALSE(index.AnyWithin(Eigen::Vector3f::Zero(), 1e6f));
}

TEST(PointIndex, NormalsOfAPlane) {
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j) pts.emplace_back(i * 0.5f, j * 0.5f, 0.2f * i);
  const PointIndex index(pts);
  const Eigen::Vector3f expected = Eigen::Vector3f(-0.2f, 0, 0.5f).normalized();
  for (const auto& n : EstimateNormals(index, 10)) {
    EXPECT_NEAR(std::abs(n.dot(expected)), 1.0f, 1e-4f);
  }
}

}  // namespace
}  // namespace perseus

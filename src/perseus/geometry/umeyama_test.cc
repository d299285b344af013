#include "perseus/geometry/umeyama.h"

#include <gtest/gtest.h>

#include "perseus/geometry/test_util.h"
#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus {
namespace {

TEST(Umeyama, RecoversKnownSimilarityFromNoisyPoints) {
  Rng rng = testing::TestRng();
  const Sim3 truth(37.5, Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Vec3(1, 2, -1).normalized())),
                   Vec3(120, -40, 900));
  std::vector<Vec3> src, dst;
  for (int i = 0; i < 500; ++i) {
    const Vec3 p = rng.NormalVector<3>(1.0);
    src.push_back(p);
    dst.push_back(truth * p + rng.NormalVector<3>(0.1));  // 0.1 mm noise
  }
  const AlignmentResult r = AlignUmeyama(src, dst, /*with_scale=*/true);
  EXPECT_NEAR(r.dst_from_src.scale() / truth.scale(), 1.0, 2e-3);
  EXPECT_LT((r.dst_from_src.translation() - truth.translation()).norm(), 0.1);
  EXPECT_LT((r.dst_from_src.rotation().inverse() * truth.rotation()).vec().norm() * 2, 2e-3);
  EXPECT_NEAR(r.rmse, 0.1 * std::sqrt(3.0), 0.02);
  EXPECT_EQ(r.num_points, 500);
}

TEST(Umeyama, RigidModeKeepsUnitScale) {
  Rng rng = testing::TestRng();
  const SE3 truth = testing::RandomPose(rng, 10.0);
  std::vector<Vec3> src, dst;
  for (int i = 0; i < 20; ++i) {
    src.push_back(rng.NormalVector<3>(5.0));
    dst.push_back(truth * src.back());
  }
  const AlignmentResult r = AlignUmeyama(src, dst, false);
  EXPECT_DOUBLE_EQ(r.dst_from_src.scale(), 1.0);
  EXPECT_TRUE(testing::PoseNear(r.dst_from_src.RigidPart(), truth, 1e-9, 1e-9));
  EXPECT_LT(r.rmse, 1e-9);
}

TEST(Umeyama, RejectsDegenerateInput) {
  std::vector<Vec3> line = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0), Vec3(3, 0, 0)};
  EXPECT_THROW(AlignUmeyama(line, line, true), InputError);
  EXPECT_THROW(AlignUmeyama({Vec3::Zero(), Vec3::Ones()}, {Vec3::Zero(), Vec3::Ones()}, true),
               InputError);
  std::vector<Vec3> a = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  std::vector<Vec3> b = a;
  b[1].x() = std::nan("");
  EXPECT_THROW(AlignUmeyama(a, b, true), InputError);
  EXPECT_THROW(AlignUmeyama(a, {Vec3::Zero()}, true), InputError);
}

}  // namespace
}  // namespace perseus

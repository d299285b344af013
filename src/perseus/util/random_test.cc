#include "perseus/util/random.h"

#include <gtest/gtest.h>

#include "perseus/util/testing.h"

namespace perseus {
namespace {

TEST(Rng, SameSeedSameStream) {
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) {
    const double va = a.Uniform();
    EXPECT_EQ(va, b.Uniform());
    EXPECT_GE(va, 0.0);
    EXPECT_LT(va, 1.0);
  }
  EXPECT_NE(Rng(42).Uniform(), c.Uniform());
}

TEST(Rng, TestSeedIsStablePerTest) {
  EXPECT_EQ(testing::TestSeed(), testing::TestSeed());
  EXPECT_EQ(testing::TestRng().Uniform(), testing::TestRng().Uniform());
}

TEST(Rng, NormalHasRequestedMoments) {
  Rng rng = testing::TestRng();
  double sum = 0, sum_sq = 0;
  constexpr int kN = 20000;
  for (int i = 0; i < kN; ++i) {
    const double v = rng.Normal(2.0, 0.5);
    sum += v;
    sum_sq += v * v;
  }
  const double mean = sum / kN;
  EXPECT_NEAR(mean, 2.0, 0.02);
  EXPECT_NEAR(std::sqrt(sum_sq / kN - mean * mean), 0.5, 0.02);
}

TEST(MixSeed, SpreadsNeighbouringSeeds) {
  EXPECT_NE(MixSeed(1), MixSeed(2));
  EXPECT_NE(MixSeed(1, 0), MixSeed(1, 1));
}

}  // namespace
}  // namespace perseus

#include "perseus/util/statistics.h"

#include <gtest/gtest.h>

namespace perseus {
namespace {

TEST(Median, OddEvenAndEmpty) {
  EXPECT_EQ(Median(std::vector<double>{3, 1, 2}), 2.0);
  EXPECT_EQ(Median(std::vector<double>{4, 1, 3, 2}), 3.0);  // the upper middle value
  EXPECT_EQ(Median(std::vector<float>{}, 1.0f), 1.0f);
  EXPECT_EQ(Median(std::vector<double>{}), 0.0);
  const std::vector<int> v = {5, 9, 1};
  EXPECT_EQ(Median(v), 5);
  EXPECT_EQ(v, (std::vector<int>{5, 9, 1}));  // the argument is a copy
}

}  // namespace
}  // namespace perseus

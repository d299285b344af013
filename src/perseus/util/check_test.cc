#include "perseus/util/check.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace perseus {
namespace {

using ::testing::HasSubstr;

std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no exception";
}

TEST(Check, ComparisonNamesExpectedAndFound) {
  const double fx = -3.0;
  const std::string msg =
      MessageOf([&] { PERSEUS_CHECK_GT(fx, 0.0, "{}: camera_matrix", "cam.yaml"); });
  EXPECT_THAT(msg, HasSubstr("cam.yaml: camera_matrix"));
  EXPECT_THAT(msg, HasSubstr("expected fx > 0.0"));
  EXPECT_THAT(msg, HasSubstr("fx = -3"));
}

TEST(Check, ComparisonWithAConstantShowsOnlyTheExpression) {
  const int every = 0;
  EXPECT_EQ(MessageOf([&] { PERSEUS_CHECK_GE(every, 1, "frame source: every"); }),
            "frame source: every: expected every >= 1, found every = 0");
  EXPECT_EQ(MessageOf([&] { PERSEUS_CHECK_GT(every, 0.0); }),
            "expected every > 0.0, found every = 0");
  const int rows = 3, cols = 4;
  EXPECT_EQ(MessageOf([&] { PERSEUS_CHECK_EQ(rows, cols, "m.yaml"); }),
            "m.yaml: expected rows == cols, found rows = 3 and cols = 4");
  EXPECT_EQ(MessageOf([] { PERSEUS_CHECK_LT(2, 1); }), "expected 2 < 1, found 2 = 2 and 1 = 1");
}

TEST(Check, PassingChecksDoNotThrow) {
  EXPECT_NO_THROW(PERSEUS_CHECK(1 + 1 == 2, "arithmetic"));
  EXPECT_NO_THROW(PERSEUS_CHECK_EQ(2, 2));
  EXPECT_NO_THROW(PERSEUS_CHECK_LE(1, 2, "x"));
}

TEST(Check, PlainCheckCarriesContextAndCondition) {
  const std::string msg = MessageOf([] { PERSEUS_CHECK(false, "robot.csv: column t_ns"); });
  EXPECT_EQ(msg, "robot.csv: column t_ns");
  EXPECT_THAT(MessageOf([] { PERSEUS_CHECK(false); }), HasSubstr("check failed: false"));
}

TEST(Check, ThrowInputFormats) {
  EXPECT_THROW(PERSEUS_THROW_INPUT("{}: line {}", "a.tum", 3), InputError);
  EXPECT_EQ(MessageOf([] { PERSEUS_THROW_INPUT("{}: line {}", "a.tum", 3); }), "a.tum: line 3");
}

TEST(Check, RequireThrowsPreconditionError) {
  EXPECT_THROW(PERSEUS_REQUIRE(false, "n={}", 3), PreconditionError);
}

}  // namespace
}  // namespace perseus

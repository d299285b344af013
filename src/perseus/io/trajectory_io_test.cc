#include "perseus/io/trajectory_io.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "perseus/geometry/test_util.h"
#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus {
namespace {

using ::testing::HasSubstr;

std::string ErrorOf(const std::string& text) {
  const std::string path = testing::TempDir() + "/bad.tum";
  std::ofstream(path) << text;
  try {
    ReadTum(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(TrajectoryIo, RoundTripKeepsNanosecondsAndPoses) {
  Rng rng = testing::TestRng();
  Trajectory traj;
  int64_t t = 1'700'000'000'123'456'789LL;
  for (int i = 0; i < 50; ++i) {
    traj.Append(t, testing::RandomPose(rng, 30.0));
    t += 33'333'333;
  }
  const std::string path = testing::TempDir() + "/t.tum";
  WriteTum(path, traj);
  const Trajectory r = ReadTum(path);
  ASSERT_EQ(r.size(), traj.size());
  for (size_t i = 0; i < r.size(); ++i) {
    EXPECT_EQ(r.poses()[i].t_ns, traj.poses()[i].t_ns);
    EXPECT_TRUE(testing::PoseNear(r.poses()[i].pose, traj.poses()[i].pose, 1e-5, 1e-8));
  }
}

TEST(TrajectoryIo, ParsesSecondsExactly) {
  EXPECT_EQ(ParseSecondsToNs("1700000000.123456789", "x"), 1'700'000'000'123'456'789LL);
  EXPECT_EQ(ParseSecondsToNs("0.5", "x"), 500'000'000LL);
  EXPECT_EQ(ParseSecondsToNs("12", "x"), 12'000'000'000LL);
  EXPECT_EQ(ParseSecondsToNs("1.5e-3", "x"), 1'500'000LL);
  EXPECT_EQ(FormatNsAsSeconds(1'500'000LL), "0.001500000");
  EXPECT_THROW(ParseSecondsToNs("abc", "x"), InputError);
}

TEST(TrajectoryIo, MalformedFilesNameTheLine) {
  EXPECT_THAT(ErrorOf("# c\n0 0 0 0 0 0 0 1\n1 0 0 0 0 0\n"), HasSubstr("line 3: expected 8"));
  EXPECT_THAT(ErrorOf("0 0 0 x 0 0 0 1\n"), HasSubstr("column 4"));
  EXPECT_THAT(ErrorOf("0 0 0 0 0 0 0 2\n"), HasSubstr("unit norm"));
  EXPECT_THAT(ErrorOf("1 0 0 0 0 0 0 1\n0.5 0 0 0 0 0 0 1\n"), HasSubstr("must increase"));
  EXPECT_THAT(ErrorOf("# only comments\n"), HasSubstr("no poses"));
}

}  // namespace
}  // namespace perseus

#include "perseus/io/robot_log_io.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "perseus/geometry/test_util.h"
#include "perseus/io/trajectory_io.h"
#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus {
namespace {

using ::testing::HasSubstr;

TEST(RobotLogIo, CsvRoundTrip) {
  Rng rng = testing::TestRng();
  Trajectory log;
  for (int i = 0; i < 100; ++i)
    log.Append(5'000'000'000LL + i * 10'000'000LL, testing::RandomPose(rng, 200.0));
  const std::string path = testing::TempDir() + "/robot.csv";
  WriteRobotLog(path, log);
  const Trajectory r = ReadRobotLog(path);
  ASSERT_EQ(r.size(), 100u);
  for (size_t i = 0; i < r.size(); ++i) {
    EXPECT_EQ(r.poses()[i].t_ns, log.poses()[i].t_ns);
    EXPECT_TRUE(testing::PoseNear(r.poses()[i].pose, log.poses()[i].pose, 1e-5, 1e-8));
  }
}

TEST(RobotLogIo, AcceptsTum) {
  Trajectory log;
  log.Append(1'000'000'000, SE3());
  log.Append(2'000'000'000, SE3(Eigen::Quaterniond::Identity(), Vec3(1, 2, 3)));
  const std::string path = testing::TempDir() + "/robot.tum";
  WriteTum(path, log);
  EXPECT_EQ(ReadRobotLog(path).size(), 2u);
}

TEST(RobotLogIo, MalformedRowsAreNamed) {
  const std::string path = testing::TempDir() + "/bad.csv";
  auto error_of = [&](const std::string& text) -> std::string {
    std::ofstream(path) << text;
    try {
      ReadRobotLog(path);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_THAT(error_of("time,x,y,z\n1,2,3,4\n"), HasSubstr("expected the header"));
  EXPECT_THAT(error_of("t_ns,x_mm,y_mm,z_mm,qx,qy,qz,qw\n10,1,2,3,0,0,0,1\n20,1,2,3,0,0,1\n"),
              HasSubstr("line 3: expected 8"));
  EXPECT_THAT(error_of("t_ns,x_mm,y_mm,z_mm,qx,qy,qz,qw\n1.5,1,2,3,0,0,0,1\n"),
              HasSubstr("column t_ns"));
  EXPECT_THAT(error_of("t_ns,x_mm,y_mm,z_mm,qx,qy,qz,qw\n1,1,nan,3,0,0,0,1\n"),
              HasSubstr("column y_mm"));
  EXPECT_THAT(error_of("t_ns,x_mm,y_mm,z_mm,qx,qy,qz,qw\n"), HasSubstr("no rows"));
}

}  // namespace
}  // namespace perseus

#include "perseus/io/transform_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "perseus/geometry/test_util.h"
#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus {
namespace {

using ::testing::HasSubstr;

TEST(TransformIo, RoundTripWithExtras) {
  Rng rng = testing::TestRng();
  const SE3 X = testing::RandomPose(rng, 100.0);
  const std::string path = testing::TempDir() + "/handeye.yaml";
  WriteTransformYaml(path, "ee_from_cam", X.Matrix(), {{"rmse_mm", 0.12}});
  EXPECT_TRUE(testing::PoseNear(ReadRigidTransformYaml(path, "ee_from_cam"), X, 1e-9, 1e-9));
  EXPECT_DOUBLE_EQ(ReadYamlScalar(path, "rmse_mm", -1), 0.12);
  EXPECT_DOUBLE_EQ(ReadYamlScalar(path, "absent", -1), -1);
}

TEST(TransformIo, NonRigidAndMissingAreClearErrors) {
  const std::string path = testing::TempDir() + "/bad.yaml";
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(0, 0) = 2.0;  // a scaled axis
  WriteTransformYaml(path, "ee_from_cam", m);
  try {
    ReadRigidTransformYaml(path, "ee_from_cam");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("not a rigid transform"));
    EXPECT_THAT(e.what(), HasSubstr("bad.yaml"));
  }
  EXPECT_THROW(ReadTransformYaml(path, "base_from_ct"), InputError);
  EXPECT_THROW(ReadTransformYaml(testing::TempDir() + "/none.yaml", "x"), InputError);
}

}  // namespace
}  // namespace perseus

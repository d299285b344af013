#include "perseus/eval/placement.h"

#include <gtest/gtest.h>

#include "perseus/io/transform_io.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/testing.h"

namespace perseus::eval {
namespace {

const Sim3 kT(37.5, Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Vec3(1, 2, -1).normalized())),
              Vec3(10, -20, 30));

TEST(Placement, ReadsA4x4SimilarityWrittenByTransformIo) {
  const std::string path = testing::TempDir() + "/registration.yaml";
  WriteTransformYaml(path, "ct_from_slam", kT.Matrix(), {{"rmse", 0.3}, {"scale", 37.5}});
  const Sim3 T = ReadSimilarityYaml(path);
  EXPECT_NEAR(T.scale(), 37.5, 1e-9);
  EXPECT_LT((T.Matrix() - kT.Matrix()).norm(), 1e-9);
  // base_from_slam is found too, and a named field is honoured.
  WriteTransformYaml(path, "base_from_slam", kT.Matrix());
  EXPECT_LT((ReadSimilarityYaml(path).Matrix() - kT.Matrix()).norm(), 1e-9);
  EXPECT_THROW(ReadSimilarityYaml(path, "ct_from_map"), InputError);
}

TEST(Placement, ReadsScaleRotationTranslationFields) {
  const std::string path = testing::TempDir() + "/registration.yaml";
  const Mat3 R = kT.rotation_matrix();
  WriteTextFileAtomically(
      path,
      fmt::format("%YAML:1.0\n---\nct_from_slam:\n  scale: 37.5\n  R: !!opencv-matrix\n"
                  "    rows: 3\n    cols: 3\n    dt: d\n    data: [{}, {}, {}, {}, {}, {}, "
                  "{}, {}, {}]\n  t: !!opencv-matrix\n    rows: 3\n    cols: 1\n    dt: d\n"
                  "    data: [10, -20, 30]\n",
                  R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)));
  const Sim3 T = ReadSimilarityYaml(path);
  EXPECT_NEAR(T.scale(), 37.5, 1e-9);
  EXPECT_LT((T.Matrix() - kT.Matrix()).norm(), 1e-6);
}

// A 4×4 matrix as a YAML flow list of rows, as yaml-cpp writes meta.yaml.
std::string YamlRows(const Mat4& m) {
  std::string rows;
  for (int r = 0; r < 4; ++r)
    rows += fmt::format("{}[{:.17g}, {:.17g}, {:.17g}, {:.17g}]", r ? ", " : "", m(r, 0), m(r, 1),
                        m(r, 2), m(r, 3));
  return rows;
}

TEST(Placement, ReadsAPlainListOfRowsAndInverts) {
  // meta.yaml of a simulated dataset (yaml-cpp, no OpenCV header): base_from_ct as rows.
  const std::string path = testing::TempDir() + "/meta.yaml";
  const Mat4 m = kT.Matrix();
  const std::string rows = YamlRows(m);
  WriteTextFileAtomically(path, "phantom: cao\nseed: 1\nbase_from_ct: [" + rows + "]\n");
  EXPECT_LT((ReadSimilarityYaml(path, "base_from_ct").Matrix() - m).norm(), 1e-9);
  EXPECT_LT(
      (ReadSimilarityYaml(path, "base_from_ct", /*invert=*/true).Matrix() - kT.Inverse().Matrix())
          .norm(),
      1e-9);
}

TEST(Placement, ReadsBaseFromCtNestedInADatasetMetaYaml) {
  // What the simulator writes: integer map keys (which OpenCV's YAML parser rejects) and
  // base_from_ct under `robot:`.
  const std::string path = testing::TempDir() + "/meta.yaml";
  const Mat4 m = kT.Matrix();
  const std::string rows = YamlRows(m);
  WriteTextFileAtomically(path,
                          "phantom: cao\nlabels:\n  0: wall\n  1: tumour\nrobot:\n  "
                          "rate_hz: 100\n  base_from_ct: [" +
                              rows + "]\n");
  EXPECT_TRUE(YamlHasField(path, "base_from_ct"));
  EXPECT_LT(
      (ReadSimilarityYaml(path, "base_from_ct", /*invert=*/true).Matrix() - kT.Inverse().Matrix())
          .norm(),
      1e-9);
  WriteTextFileAtomically(path, "robot:\n  base_from_ct: [[1, 2], [3, 4], [5, 6], [7, 8]]\n");
  EXPECT_THROW(ReadSimilarityYaml(path, "base_from_ct"), InputError);
}

TEST(Placement, RejectsWhatIsNotASimilarity) {
  const std::string path = testing::TempDir() + "/registration.yaml";
  Mat4 shear = kT.Matrix();
  shear(0, 1) += 0.5;
  WriteTransformYaml(path, "ct_from_slam", shear);
  EXPECT_THROW(ReadSimilarityYaml(path), InputError);
  // A rigid matrix with a separate, contradicting scale.
  WriteTransformYaml(path, "ct_from_slam", kT.RigidPart().Matrix(), {{"scale", 37.5}});
  EXPECT_THROW(ReadSimilarityYaml(path), InputError);
  WriteTransformYaml(path, "something_else", kT.Matrix());
  EXPECT_THROW(ReadSimilarityYaml(path), InputError);
  EXPECT_THROW(ReadSimilarityYaml(path + ".missing"), InputError);
}

TEST(Placement, TransformCloudMovesPointsAndRotatesNormals) {
  PointCloud c;
  c.points.emplace_back(1, 2, 3);
  c.normals.emplace_back(0, 0, 1);
  const PointCloud t = TransformCloud(kT, c);
  EXPECT_LT((t.points[0].cast<double>() - kT * Vec3(1, 2, 3)).norm(), 1e-3);
  EXPECT_LT((t.normals[0].cast<double>() - kT.rotation_matrix() * Vec3::UnitZ()).norm(), 1e-6);
}

}  // namespace
}  // namespace perseus::eval

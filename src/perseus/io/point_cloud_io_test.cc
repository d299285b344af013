#include "perseus/io/point_cloud_io.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus {
namespace {

using ::testing::HasSubstr;

PointCloud RandomCloud(Rng& rng, size_t n) {
  PointCloud c;
  for (size_t i = 0; i < n; ++i) {
    c.points.push_back(rng.NormalVector<3>(10.0).cast<float>());
    c.colors.push_back(Color8(rng.UniformInt(0, 255), rng.UniformInt(0, 255), 7));
    c.labels.push_back(static_cast<uint8_t>(i % 4));
    c.confidences.push_back(static_cast<float>(rng.Uniform()));
    c.keyframes.push_back(static_cast<uint32_t>(i / 3));
    c.pixels.push_back(static_cast<uint32_t>(i * 7919));
    c.normals.push_back(rng.NormalVector<3>(1.0).normalized().cast<float>());
  }
  return c;
}

std::string ErrorOf(const std::string& path) {
  try {
    ReadPly(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(PointCloudIo, BinaryRoundTripKeepsEveryAttribute) {
  Rng rng = testing::TestRng();
  const PointCloud c = RandomCloud(rng, 1000);
  const std::string path = testing::TempDir() + "/c.ply";
  WritePly(path, c);
  const PointCloud r = ReadPly(path);
  ASSERT_EQ(r.size(), c.size());
  EXPECT_EQ(r.points, c.points);
  EXPECT_EQ(r.colors, c.colors);
  EXPECT_EQ(r.labels, c.labels);
  EXPECT_EQ(r.confidences, c.confidences);
  EXPECT_EQ(r.keyframes, c.keyframes);
  EXPECT_EQ(r.pixels, c.pixels);
  EXPECT_EQ(r.normals, c.normals);
}

TEST(PointCloudIo, PointsOnlyAndEmptyClouds) {
  PointCloud c;
  c.points = {Eigen::Vector3f(1, 2, 3)};
  const std::string path = testing::TempDir() + "/p.ply";
  WritePly(path, c);
  const PointCloud r = ReadPly(path);
  EXPECT_EQ(r.points, c.points);
  EXPECT_TRUE(r.colors.empty());
  EXPECT_TRUE(r.labels.empty());
  WritePly(path, PointCloud{});
  EXPECT_TRUE(ReadPly(path).empty());
}

TEST(PointCloudIo, ReadsAsciiAndDoubleAndSkipsUnknownProperties) {
  const std::string path = testing::TempDir() + "/a.ply";
  std::ofstream(path) << "ply\nformat ascii 1.0\ncomment from elsewhere\n"
                      << "element vertex 2\nproperty double x\nproperty double y\n"
                      << "property double z\nproperty float intensity\nproperty uchar red\n"
                      << "property uchar green\nproperty uchar blue\n"
                      << "element face 0\nproperty list uchar int vertex_indices\nend_header\n"
                      << "1.5 2 3 0.3 255 0 10\n-1 -2 -3 0.1 0 128 0\n";
  const PointCloud r = ReadPly(path);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r.points[0], Eigen::Vector3f(1.5f, 2, 3));
  EXPECT_EQ(r.colors[1], Color8(0, 128, 0));
}

TEST(PointCloudIo, CorruptFilesAreClearErrors) {
  const std::string dir = testing::TempDir();
  std::ofstream(dir + "/not.ply") << "hello\n";
  EXPECT_THAT(ErrorOf(dir + "/not.ply"), HasSubstr("not a PLY file"));

  std::ofstream(dir + "/nohdr.ply") << "ply\nformat binary_little_endian 1.0\nelement vertex 3\n";
  EXPECT_THAT(ErrorOf(dir + "/nohdr.ply"), HasSubstr("end_header"));

  std::ofstream(dir + "/noxyz.ply") << "ply\nformat ascii 1.0\nelement vertex 1\n"
                                    << "property float x\nend_header\n1\n";
  EXPECT_THAT(ErrorOf(dir + "/noxyz.ply"), HasSubstr("lacks x, y or z"));

  // A binary file cut short.
  Rng rng = testing::TestRng();
  WritePly(dir + "/full.ply", RandomCloud(rng, 100));
  std::ifstream in(dir + "/full.ply", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(dir + "/cut.ply", std::ios::binary) << bytes.substr(0, bytes.size() - 500);
  const std::string msg = ErrorOf(dir + "/cut.ply");
  EXPECT_THAT(msg, HasSubstr("truncated: expected 100 vertices"));
  EXPECT_THAT(msg, HasSubstr("cut.ply"));

  std::ofstream(dir + "/nan.ply") << "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                                  << "property float y\nproperty float z\nend_header\nnan 0 0\n";
  EXPECT_THAT(ErrorOf(dir + "/nan.ply"), HasSubstr("non-finite"));
  EXPECT_THAT(ErrorOf(dir + "/missing.ply"), HasSubstr("does not exist"));
}

TEST(PointCloudIo, AppendChecksAttributes) {
  Rng rng = testing::TestRng();
  PointCloud a = RandomCloud(rng, 5);
  a.Append(RandomCloud(rng, 3));
  EXPECT_EQ(a.size(), 8u);
  EXPECT_EQ(a.labels.size(), 8u);
  PointCloud bare;
  bare.points.push_back(Eigen::Vector3f::Zero());
  EXPECT_THROW(a.Append(bare), PreconditionError);
}

}  // namespace
}  // namespace perseus

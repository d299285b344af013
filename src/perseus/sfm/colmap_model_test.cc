#include "perseus/sfm/colmap_model.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus::sfm {
namespace {

using ::testing::HasSubstr;

void Write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// A tiny model as COLMAP 3.8's model_converter writes it: two images, two points.
void WriteModel(const std::string& dir) {
  Write(dir + "/cameras.txt",
        "# Camera list with one line of data per camera:\n"
        "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
        "# Number of cameras: 1\n"
        "1 PINHOLE 192 192 82.5 82.5 96 96\n");
  Write(dir + "/images.txt",
        "# Image list with two lines of data per image:\n"
        "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
        "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
        "# Number of images: 2, mean observations per image: 1.5\n"
        "1 1 0 0 0 0 0 0 1 000000.png\n"
        "10.5 20.5 7 30 40 -1\n"
        "2 0.7071067811865476 0 0.7071067811865476 0 1 2 3 1 000004.png\n"
        "50.5 60.5 7\n");
  Write(dir + "/points3D.txt",
        "# 3D point list with one line of data per point:\n"
        "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
        "7 0.5 -1 4 200 100 50 0.25 1 0 2 0\n");
}

TEST(ColmapModel, ReadsTheTextFormat) {
  const std::string dir = testing::TempDir();
  WriteModel(dir);
  const ColmapModel m = ReadColmapTextModel(dir);
  ASSERT_EQ(m.cameras.size(), 1u);
  const ColmapCamera& c = m.cameras.at(1);
  EXPECT_EQ(c.model, "PINHOLE");
  EXPECT_EQ(c.width, 192);
  EXPECT_THAT(c.params, ::testing::ElementsAre(82.5, 82.5, 96, 96));
  ASSERT_EQ(m.images.size(), 2u);
  const ColmapImage& a = m.images.at(1);
  EXPECT_EQ(a.name, "000000.png");
  ASSERT_EQ(a.points2d.size(), 2u);
  EXPECT_EQ(a.points2d[0].point3d_id, 7);
  EXPECT_EQ(a.points2d[1].point3d_id, -1);
  EXPECT_DOUBLE_EQ(a.points2d[1].x, 30);
  // images.txt stores cam_from_world: the camera centre is -R^T t.
  const ColmapImage& b = m.images.at(2);
  EXPECT_EQ(b.name, "000004.png");
  const Vec3 centre = b.cam_from_world.Inverse().translation();
  const Vec3 expected = -(b.cam_from_world.rotation_matrix().transpose() * Vec3(1, 2, 3));
  EXPECT_LT((centre - expected).norm(), 1e-12);
  ASSERT_EQ(m.points.size(), 1u);
  const ColmapPoint& p = m.points.at(7);
  EXPECT_EQ(p.color, Color8(200, 100, 50));
  EXPECT_DOUBLE_EQ(p.error, 0.25);
  ASSERT_EQ(p.track.size(), 2u);
  EXPECT_EQ(p.track[1].image_id, 2);
  EXPECT_EQ(p.track[1].point2d_idx, 0);
}

TEST(ColmapModel, AnImageWithoutObservationsHasAnEmptySecondLine) {
  const std::string path = testing::TempDir() + "/images.txt";
  Write(path,
        "# header\n"
        "1 1 0 0 0 0 0 0 1 a.png\n"
        "\n"
        "2 1 0 0 0 0 0 1 1 b.png\n"
        "1 2 -1\n");
  const auto images = ReadColmapImages(path);
  ASSERT_EQ(images.size(), 2u);
  EXPECT_TRUE(images.at(1).points2d.empty());
  EXPECT_EQ(images.at(2).points2d.size(), 1u);
}

// Each malformed file gives one line naming the file and the line.
void ExpectError(const std::string& file, const std::string& text, const std::string& what) {
  const std::string dir = testing::TempDir();
  WriteModel(dir);
  Write(dir + "/" + file, text);
  try {
    ReadColmapTextModel(dir);
    ADD_FAILURE() << "no error for " << file << ": " << text;
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(file)) << e.what();
    EXPECT_THAT(e.what(), HasSubstr(what)) << e.what();
  }
}

TEST(ColmapModel, MalformedInputsAreClearErrors) {
  ExpectError("cameras.txt", "1 PINHOLE 192\n", "line 1: expected CAMERA_ID MODEL WIDTH HEIGHT");
  ExpectError("cameras.txt", "1 PINHOLE 192 192 80 80 96\n", "PINHOLE camera has 4 parameters");
  ExpectError("cameras.txt", "1 PINHOLE 192 192 80 x 96 96\n", "PARAM is not a number: 'x'");
  ExpectError("cameras.txt", "1 PINHOLE 192 192 1 1 1 1\n1 PINHOLE 192 192 1 1 1 1\n",
              "line 2: camera 1 is listed twice");
  ExpectError("images.txt", "1 1 0 0 0 0 0 0 1\n\n", "line 1: expected IMAGE_ID QW");
  ExpectError("images.txt", "1 2 0 0 0 0 0 0 1 a.png\n\n", "not a unit quaternion");
  ExpectError("images.txt", "1 1 0 0 0 0 0 0 1 000000.png\n1 2\n", "line 2: the 2D points");
  ExpectError("images.txt", "# c\n1 1 0 0 0 0 0 0 1 000000.png", "has no line of 2D points");
  ExpectError("images.txt", "1 1 0 0 0 0 0 0 9 000000.png\n\n", "camera 9");
  ExpectError("points3D.txt", "7 0.5 -1 4 200 100 50\n", "line 1: expected POINT3D_ID");
  ExpectError("points3D.txt", "7 0.5 -1 4 300 100 50 0.1 1 0\n", "not in 0..255");
  ExpectError("points3D.txt", "7 0.5 -1 nan 200 100 50 0.1 1 0\n", "Z is not a number");
  ExpectError("points3D.txt", "7 0.5 -1 4 200 100 50 0.1 5 0\n", "image 5");
  ExpectError("points3D.txt", "7 0.5 -1 4 200 100 50 0.1 1 3\n", "observation 3 of image 1");
}

TEST(ColmapModel, MissingFileNamesIt) {
  const std::string dir = testing::TempDir();
  try {
    ReadColmapTextModel(dir);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cameras.txt"));
  }
}

}  // namespace
}  // namespace perseus::sfm

// A COLMAP sparse model read from its text export (`colmap model_converter --output_type TXT`):
// cameras.txt, images.txt and points3D.txt. Our own reader of the documented text format
// (https://colmap.github.io/format.html), so the rest of PERSEUS never links COLMAP.
//
//   cameras.txt   CAMERA_ID MODEL WIDTH HEIGHT PARAMS...
//   images.txt    two lines per image:
//                   IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME     (cam_from_world)
//                   X Y POINT3D_ID  X Y POINT3D_ID ...               (may be empty; -1 = none)
//   points3D.txt  POINT3D_ID X Y Z R G B ERROR IMAGE_ID POINT2D_IDX ...
//
// Lines starting with '#' are comments. Pixel coordinates follow COLMAP's convention: the centre
// of the top-left pixel is (0.5, 0.5).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "perseus/geometry/se3.h"
#include "perseus/io/point_cloud_io.h"

namespace perseus::sfm {

struct ColmapCamera {
  int64_t id = 0;
  std::string model;  // "PINHOLE", "SIMPLE_RADIAL", ...
  int width = 0, height = 0;
  std::vector<double> params;
};

struct ColmapObservation {
  double x = 0, y = 0;      // pixel, COLMAP convention (top-left pixel centre at 0.5, 0.5)
  int64_t point3d_id = -1;  // -1: not triangulated
};

struct ColmapImage {
  int64_t id = 0;
  int64_t camera_id = 0;
  std::string name;
  SE3 cam_from_world;
  std::vector<ColmapObservation> points2d;
};

struct ColmapTrackElement {
  int64_t image_id = 0;
  int64_t point2d_idx = 0;
};

struct ColmapPoint {
  int64_t id = 0;
  Vec3 xyz = Vec3::Zero();
  Color8 color = Color8(0, 0, 0);
  double error = 0;  // mean reprojection error (px)
  std::vector<ColmapTrackElement> track;
};

struct ColmapModel {
  std::map<int64_t, ColmapCamera> cameras;
  std::map<int64_t, ColmapImage> images;  // the registered images
  std::map<int64_t, ColmapPoint> points;
};

// Each reader throws InputError naming the file and line for a malformed line (too few or
// non-numeric fields, a non-unit quaternion, a duplicate id) or an unreadable file.
std::map<int64_t, ColmapCamera> ReadColmapCameras(const std::string& path);
std::map<int64_t, ColmapImage> ReadColmapImages(const std::string& path);
std::map<int64_t, ColmapPoint> ReadColmapPoints(const std::string& path);

// Reads the three files of `dir` and checks that they refer to each other consistently (an
// image's camera exists, a track names an existing image and observation).
ColmapModel ReadColmapTextModel(const std::string& dir);

}  // namespace perseus::sfm

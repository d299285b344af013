// Pictures of a point cloud: orthographic views drawn with a z-buffer, for a user who would rather
// look at a map than read its PLY (`perseus run` writes map.png; `perseus eval`'s distance heat
// map uses the same views).
//
// The map picture shows the lumen opened along its length: the cloud's principal axis (largest
// spread: along the lumen) runs left to right, and the cloud is cut in two by the plane through
// its mean that holds that axis and the second one (the camera path, when given, runs left to
// right). The left panel looks at one half from the
// cut, the right panel at the other, so each shows the inside of its half of the wall, as the
// camera saw it, and together they show the whole wall. Target points are drawn in their class
// colour, the other points in the colour of the image; the camera path is drawn over both.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "perseus/geometry/principal_axes.h"
#include "perseus/io/point_cloud_io.h"
#include "perseus/mapping/segmented_map.h"

namespace perseus::mapping {

// An orthographic view: a point p goes to pixel origin_px + px_per_unit · (right·(p − centre),
// −up·(p − centre)), and the nearer of two points on a pixel is the one with the smaller
// toward·(p − centre) (`toward` points away from the viewer).
struct OrthographicView {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d right = Eigen::Vector3d::UnitX(), up = Eigen::Vector3d::UnitY(),
                  away = Eigen::Vector3d::UnitZ();
  double px_per_unit = 1;
  cv::Point2d origin_px;

  cv::Point2d Project(const Eigen::Vector3d& p) const;
  double Depth(const Eigen::Vector3d& p) const { return away.dot(p - centre); }
};

// The view along `away` (right × up) with `right` and `up` as image axes, centred on the points
// in `area` and scaled so that they fit into it (or at `px_per_unit` when that is > 0).
OrthographicView FitView(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3d& centre,
                         const Eigen::Vector3d& right, const Eigen::Vector3d& up,
                         const cv::Rect& area, double px_per_unit = 0);

// Draws each selected point (all when `selected` is empty) as a square of side 2·radius + 1 in
// its BGR colour where it is nearer than what `depth` (CV_32F, the image's size; +inf where
// nothing is drawn yet) holds, clipped to `clip`.
void SplatPoints(const OrthographicView& view, const std::vector<Eigen::Vector3f>& points,
                 const std::vector<cv::Vec3b>& bgr, const std::vector<bool>& selected, int radius,
                 const cv::Rect& clip, cv::Mat* image, cv::Mat* depth);

struct MapPictureOptions {
  int width = 1600;  // the whole picture (two panels, a title line and a legend)
  int height = 600;
  int point_radius_px = 1;
  // Unit of the map's coordinates for the scale bar ("mm" for a metric or registered map).
  std::string unit = "mm";
  bool Check() const;
};

// The picture (8-bit BGR) of `map.all` opened along the lumen, with `camera_path` (camera
// centres in the map's frame, in order) drawn over it, a legend of `classes` and a scale bar.
// An empty map gives a picture that says so.
cv::Mat RenderMapPicture(const SegmentedMap& map, const std::vector<Eigen::Vector3d>& camera_path,
                         const std::vector<ClassInfo>& classes, const MapPictureOptions& options,
                         const std::string& title);

// One keyframe as the keyframe sheet shows it.
struct KeyframeTile {
  int frame_index = 0;
  cv::Mat image;   // CV_8UC3 BGR, the rectified frame SLAM saw
  cv::Mat labels;  // CV_8U label map (nearest-neighbour to the image), or empty
  cv::Mat depth;   // CV_32F depth in the map's unit (any size; 0 or NaN: none), or empty
};

// A sheet of keyframes, one row each: the frame, its segmentation over it (class colours at half
// strength, class borders drawn), and its depth after bundle adjustment (OpenCV's TURBO colour
// map in log depth from the 2nd to the 98th percentile of every row's depth, near red, far blue,
// black where there is none, with a colour bar in `unit`). Each tile is `tile_px` wide.
cv::Mat RenderKeyframeSheet(const std::vector<KeyframeTile>& tiles,
                            const std::vector<ClassInfo>& classes, const std::string& unit,
                            const std::string& title, int tile_px = 256);

}  // namespace perseus::mapping

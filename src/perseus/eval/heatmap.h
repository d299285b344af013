// Heat maps of the closest-point distance: a coloured PLY and a PNG rendering with a colour bar.
//
// Colour scale: OpenCV's COLORMAP_JET over [0, max_mm]: 0 mm dark blue, max_mm/2 green-yellow,
// ≥ max_mm dark red (distances above max_mm are clamped). The scale is written into the PNG's
// colour bar and into the evaluation JSON.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "perseus/io/point_cloud_io.h"

namespace perseus::eval {

struct HeatmapOptions {
  // Distance shown in the reddest colour (mm); larger ones are clamped.
  double max_mm = 2.0;
  // PNG size; the cloud is fit into it (orthographic view along its axis of least spread, the
  // near side drawn over the far side).
  int width = 1024;
  int height = 768;
  // Splat radius of a point in pixels (0: one pixel).
  int point_radius_px = 1;
  bool Check() const;
};

// RGB colour of a distance.
Color8 DistanceColor(double distance_mm, double max_mm);

// A copy of `cloud` with colours from `distances` (one per point).
PointCloud ColorByDistance(const PointCloud& cloud, const std::vector<float>& distances,
                           double max_mm);

// An 8-bit BGR image of the coloured cloud with a colour bar labelled in mm and `title`.
cv::Mat RenderHeatmap(const PointCloud& colored, const HeatmapOptions& options,
                      const std::string& title);

// Writes the PNG atomically; throws InputError if it cannot.
void WritePng(const std::string& path, const cv::Mat& image);

}  // namespace perseus::eval

// Checkerboard calibration images rendered through the endoscope's fisheye camera. The board is
// rendered analytically: each pixel's ray (the camera model's Unproject) is intersected with the
// board plane and the squares are integrated by supersampling the pixels that an edge crosses,
// so the corners land exactly where the camera model projects them (no resampling of a texture).
//
// Board frame: origin at the first inner corner, x along the `cols` inner corners, y along the
// `rows`, z into the board (away from a camera that faces it). Squares of `square_mm`; inner
// corner (i, j) is at (i * square_mm, j * square_mm, 0); the square touching corner (0, 0) from
// (-1, -1) is black; a one-square white margin surrounds the board.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "perseus/camera/camera_model.h"
#include "perseus/geometry/se3.h"

namespace perseus::sim {

struct CheckerboardOptions {
  int cols = 9;            // inner corners along x
  int rows = 6;            // inner corners along y
  double square_mm = 1.5;  // side of a square
  int images = 20;
  int supersample = 6;  // samples per pixel side on edge pixels
  // Shares of the images that are defocused (Gaussian blur) or only partly in view.
  double blurred_fraction = 0.15;
  double partial_fraction = 0.15;
  double blur_sigma_px = 1.3;
  double noise_sigma = 0.01;  // on [0, 1] intensities
  uint64_t seed = 1;
  bool Check() const;
};

struct CheckerboardImage {
  cv::Mat image;  // CV_8UC3 BGR (grey)
  SE3 cam_from_board;
  // Where the camera model projects each inner corner (row-major: j * cols + i), and whether it
  // lies inside the image's aperture circle.
  std::vector<Vec2> corners_px;
  std::vector<bool> corner_visible;
  bool blurred = false, partial = false;
};

// The inner corners in the board frame (mm), row-major.
std::vector<Eigen::Vector3d> BoardCorners(const CheckerboardOptions& options);

// One image of the board at cam_from_board (no blur when blur_sigma_px is 0).
CheckerboardImage RenderCheckerboard(const CameraModel& camera, const CheckerboardOptions& options,
                                     const SE3& cam_from_board, double blur_sigma_px,
                                     double aperture_radius_px, uint64_t noise_seed);

// `options.images` seeded views: distances 12–25 mm, tilts up to about 35°, a few blurred or
// partly outside the aperture.
std::vector<CheckerboardImage> RenderCheckerboards(const CameraModel& camera,
                                                   const CheckerboardOptions& options,
                                                   double aperture_radius_px);

}  // namespace perseus::sim

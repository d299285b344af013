// Preprocessing of raw endoscope frames for SLAM and the learned models (DESIGN §5):
// undistort the fisheye (or distorted pinhole) image to a rectified pinhole image, crop around
// the centre of the endoscope's circular aperture so its black border is excluded, and resize to
// the SLAM input size — all folded into ONE remap table computed once, so the per-frame cost is a
// single cv::remap (plus an area pre-shrink when the raw image is much larger than the output).
//
// The output camera is an ideal pinhole (no distortion) in the same frame as the raw camera (no
// rotation), so z-depth is unchanged by the preprocessing and depth maps are remapped with
// nearest-neighbour sampling, like label maps. The output camera is exact for the output pixels:
// output pixel u looks along the ray output_camera().Unproject(u), which the raw camera images at
// the raw pixel the remap table samples.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "perseus/camera/camera_model.h"

namespace perseus {

// The endoscope's circular aperture in raw pixels. radius <= 0 means "no circle": every pixel of
// the raw image is valid.
struct EndoscopeCircle {
  double cx = 0.0;
  double cy = 0.0;
  double radius = 0.0;
  bool valid() const { return radius > 0.0; }
};

// Parses "CX,CY,R" (raw pixels) or "none" (an invalid circle); throws InputError naming `what`.
EndoscopeCircle ParseEndoscopeCircle(const std::string& text, const std::string& what);

struct CircleDetectionOptions {
  // Grey level (0..255) above which a pixel counts as lit, after a small blur.
  double threshold = 20.0;
  // Number of rays cast inward from the image border towards the centre.
  int num_rays = 360;
  // A circle is reported only if at least this share of the rays meet the lit region before
  // the image centre and strictly inside the image (the border is really there).
  double min_ray_fraction = 0.3;
  // Inlier distance (px) of the robust circle fit.
  double inlier_px = 2.0;
  bool Check() const;
};

// Finds the circular aperture of an endoscope image (BGR or grey, 8-bit): the boundary between
// the black border and the lit interior, found by casting rays inward from the image border and
// fitting a circle robustly to the first lit pixel of each. Pass the per-pixel maximum of a few
// frames for a dark scene. Returns an invalid circle (radius 0) when there is no border.
EndoscopeCircle DetectEndoscopeCircle(const cv::Mat& image,
                                      const CircleDetectionOptions& options = {});

struct PreprocessorOptions {
  // Output (SLAM input) size in pixels; both must be multiples of 8 (DESIGN §6 grid).
  int output_width = 384;
  int output_height = 384;
  // Field of view of the output, between 0 (the largest centred rectangle whose pixels are all
  // valid: no black corners) and 1 (the smallest rectangle that contains every valid raw pixel:
  // nothing is lost, corners are black). Interpolated linearly in the rectified image plane.
  double balance = 0.0;
  // The endoscope circle in raw pixels; invalid (the default) = no circle, the whole raw image
  // is valid. Use DetectEndoscopeCircle to find it.
  EndoscopeCircle circle;
  // Share of the circle's radius excluded at its rim (the rim is dim and blurred).
  double crop_margin = 0.03;
  // Half field of view (degrees) of the wider output axis is capped here: a pinhole cannot show
  // 90°, and near it the rectified image is stretched absurdly.
  double max_half_fov_deg = 70.0;
  // When one output pixel covers more than this many raw pixels (linear), the raw frame is first
  // shrunk by an integer factor with area averaging (anti-aliasing), then remapped.
  double prefilter_above = 2.0;
  bool Check() const;
};

class Preprocessor {
 public:
  // `raw` is the calibrated camera of the raw frames (fisheye or pinhole with distortion).
  // Throws InputError if the options are invalid or no valid field of view remains.
  Preprocessor(const CameraModel& raw, const PreprocessorOptions& options = {});

  struct Frame {
    cv::Mat image;       // output_width × output_height, the type of the input
    cv::Mat valid_mask;  // CV_8U, 255 where the output pixel sees the inside of the aperture
  };

  // Rectifies a raw frame (any depth/channel count cv::remap accepts, normally 8-bit BGR) with
  // bilinear interpolation; invalid pixels are 0. Throws InputError if its size is not the raw
  // camera's.
  Frame Process(const cv::Mat& raw_image) const;
  // Depth (CV_32F mm, z in the camera frame, or CV_16U) and label maps (CV_8U) in the raw
  // geometry, nearest-neighbour; invalid output pixels are 0.
  cv::Mat ProcessDepth(const cv::Mat& raw_depth) const;
  cv::Mat ProcessLabels(const cv::Mat& raw_labels) const;

  // The inverse: maps given on the output grid (depth, labels) back into the raw geometry,
  // nearest-neighbour; raw pixels that the output does not see are 0. The inverse table is
  // built on first use.
  cv::Mat UnprocessDepth(const cv::Mat& output_depth) const;
  cv::Mat UnprocessLabels(const cv::Mat& output_labels) const;
  // Same with bilinear interpolation (images, probabilities).
  cv::Mat UnprocessImage(const cv::Mat& output_image) const;

  // Where an output pixel samples the raw image, and where a raw pixel lands in the output.
  // Return false outside the respective camera's domain.
  bool OutputToRaw(const Vec2& output_px, Vec2* raw_px) const;
  bool RawToOutput(const Vec2& raw_px, Vec2* output_px) const;

  const PinholeCamera& output_camera() const { return *output_camera_; }
  const CameraModel& raw_camera() const { return *raw_camera_; }
  const PreprocessorOptions& options() const { return options_; }
  // CV_8U output-size mask, 255 where valid (the same for every frame).
  const cv::Mat& valid_mask() const { return valid_mask_; }
  // The raw-size mask of the raw pixels used (inside the circle, minus the margin).
  cv::Mat RawValidMask() const;
  // Linear raw pixels per output pixel at the output centre (> 1: the output is smaller).
  double scale() const { return scale_; }
  // Integer area pre-shrink factor applied before the remap (1 = none).
  int prefilter_factor() const { return prefilter_; }

 private:
  bool RawPixelValid(const Vec2& raw_px) const;
  cv::Mat Prefiltered(const cv::Mat& raw) const;
  void CheckRawSize(const cv::Mat& m, const char* what) const;
  void BuildInverse() const;

  PreprocessorOptions options_;
  std::unique_ptr<CameraModel> raw_camera_;
  std::unique_ptr<PinholeCamera> output_camera_;
  double scale_ = 1.0;
  int prefilter_ = 1;
  // Forward tables (output grid → prefiltered raw coordinates): float for nearest-neighbour,
  // fixed-point for the fast bilinear path.
  cv::Mat map_x_, map_y_;
  cv::Mat map_fixed_xy_, map_fixed_frac_;
  cv::Mat valid_mask_;
  // Inverse tables (raw grid → output coordinates), built lazily.
  mutable std::once_flag inverse_once_;
  mutable cv::Mat inv_x_, inv_y_;
};

}  // namespace perseus

// Segmentation precision by re-projection (DESIGN §9): how many of the map's target points land
// inside the target masks of the keyframes they are seen from.
//
// Every target point (in the map's own frame, the frame of the keyframe poses) is projected into
// every keyframe with that keyframe's estimated world_from_cam and rectified pinhole intrinsics.
// A (point, keyframe) pair counts when the point is in front of the camera and its projection
// falls inside the image (the pixel containing it, i.e. rounded coordinates). It is *inside* when
// the mask's label at that pixel is a target label. Precision = inside / counted over all pairs;
// per-keyframe shares are reported too.
//
// Occlusion: when a keyframe has a depth map (CV_32F, same size as the mask, same unit as the
// map), a point farther than the depth there by more than max(occlusion_abs, occlusion_rel ×
// depth) is occluded from that keyframe and the pair is not counted; invalid depth (0 or NaN)
// means the keyframe did not observe that pixel, and the pair is not counted either. Without a
// depth map every in-view pair is counted (occluded points then count as misses if they fall
// outside the mask, which can only lower the precision).
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "perseus/camera/camera_model.h"
#include "perseus/geometry/se3.h"
#include "perseus/io/point_cloud_io.h"

namespace perseus::eval {

// One keyframe as the evaluation needs it, independent of how SLAM stores keyframes.
struct KeyframeView {
  int64_t t_ns = 0;
  SE3 world_from_cam;    // in the frame of the evaluated target cloud
  PinholeCamera camera;  // rectified intrinsics of the mask's pixels
  cv::Mat mask;          // CV_8U label map (0 = background), camera.width() × camera.height()
  cv::Mat depth;         // optional CV_32F depth along the optical axis; empty if none
};

struct SegmentationPrecisionOptions {
  // Labels that count as target; empty means any non-zero label.
  std::vector<uint8_t> target_labels;
  // Occlusion tolerance with a depth map: absolute (map units: mm for a metric map, SLAM units
  // otherwise, hence 0 by default) and relative to the depth.
  double occlusion_abs = 0.0;
  double occlusion_rel = 0.05;
  bool Check() const;
};

struct KeyframePrecision {
  int64_t t_ns = 0;
  int64_t counted = 0;
  int64_t inside = 0;
  double precision() const { return counted > 0 ? static_cast<double>(inside) / counted : 0.0; }
};

struct SegmentationPrecision {
  int64_t num_points = 0;
  int64_t counted = 0;            // (point, keyframe) pairs in view and not occluded
  int64_t inside = 0;             // of those, inside the target mask
  int64_t occluded = 0;           // pairs dropped by the depth test (or invalid depth)
  int64_t points_never_seen = 0;  // points counted in no keyframe
  double precision = 0;           // inside / counted
  std::vector<KeyframePrecision> per_keyframe;
};

// Throws InputError when the cloud or the keyframe list is empty, a mask is not CV_8U of the
// camera's size, a depth map has the wrong type or size, or no pair could be counted.
SegmentationPrecision ComputeSegmentationPrecision(
    const PointCloud& target, const std::vector<KeyframeView>& keyframes,
    const SegmentationPrecisionOptions& options = {});

}  // namespace perseus::eval

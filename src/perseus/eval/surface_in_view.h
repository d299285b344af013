// How much of the reference surface a run's camera had in view, and how much of that it mapped.
//
// Coverage (surface_metrics.h) is a share of the whole CT surface, and a camera that never looks
// at half of an organ cannot cover it: a run's coverage is bounded by what its keyframes saw. This
// finds the CT points that at least one keyframe sees — inside the keyframe's rectified image, in
// front of the camera and not hidden behind nearer CT surface — so the coverage can also be given
// over the surface in view (covered and in view, over in view).
//
// Occlusion is tested against a z-buffer of the CT points themselves: each point is drawn as a
// small disc of the surface (a surfel, radius 0.75 × (point spacing + one z-buffer pixel)) in
// its tangent plane where the CT has normals, else facing the camera, so a sampled surface hides
// what lies behind it without a mesh and a wall seen at a grazing angle does not hide itself. A
// point is in view when its own surface at its pixel is within `depth_tolerance` (relative) plus
// one point spacing of the nearest surface there. The discs overhang a silhouette by about their
// radius, so what lies just behind an edge counts as hidden: the share in view errs low.
//
//   std::vector<CameraView> views = ...;  // per keyframe: rectified camera, ct_from_cam
//   std::vector<uint8_t> in_view = CtPointsInView(ct, views);
#pragma once

#include <cstdint>
#include <vector>

#include "perseus/camera/camera_model.h"
#include "perseus/geometry/se3.h"
#include "perseus/io/point_cloud_io.h"

namespace perseus::eval {

struct CameraView {
  PinholeCamera camera;
  SE3 ct_from_cam;  // the camera in the CT frame (mm)
};

struct SurfaceInViewOptions {
  // A point at depth z is hidden when the nearest surface at its pixel is nearer than
  // (z − spacing) / (1 + depth_tolerance).
  double depth_tolerance = 0.03;
  // The z-buffer's resolution as a share of the camera's (0.5: half the width and height).
  double zbuffer_resolution = 0.5;
  // Nearer than this (mm) a point is not in view (behind the lens).
  double min_depth_mm = 0.1;
  // The CT's point spacing (mm); 0: the median distance of a sample of points to their nearest
  // neighbour.
  double spacing_mm = 0;
  bool Check() const;
};

// Per CT point, 1 when at least one of `views` sees it, else 0. Throws InputError for invalid
// options.
std::vector<uint8_t> CtPointsInView(const PointCloud& ct, const std::vector<CameraView>& views,
                                    const SurfaceInViewOptions& options = {});

// The median nearest-neighbour distance over up to `samples` points spread over the cloud (0 for
// fewer than two points).
double MedianPointSpacing(const PointCloud& cloud, int samples = 2000);

}  // namespace perseus::eval

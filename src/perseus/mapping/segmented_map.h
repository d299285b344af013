// The segmented point cloud (DESIGN §7): every keyframe's grid inverse depth is upsampled to the
// image (edge-aware, guided by the image), each pixel is kept only if its depth agrees with
// enough neighbouring keyframes (multi-view consistency, in relative depth so the test does not
// depend on the unit), and kept pixels are back-projected with the keyframe's rectified
// intrinsics and `world_from_cam`. Labels come from the keyframe's label map; target classes
// (label > 0) are also collected separately and coloured by class.
//
// Units: the points are in the keyframe poses' world frame and unit (SLAM's normalised scale
// until TransformMap() carries them into millimetres).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "perseus/camera/camera_model.h"
#include "perseus/geometry/se3.h"
#include "perseus/geometry/sim3.h"
#include "perseus/io/point_cloud_io.h"

namespace perseus::mapping {

// A segmentation class: label value, name and display colour (RGB).
struct ClassInfo {
  uint8_t label = 0;
  std::string name;
  Color8 color = Color8(255, 0, 0);
};

// One keyframe after bundle adjustment, as the map needs it.
struct MapKeyframe {
  uint32_t id = 0;  // stored with each point (e.g. the keyframe's frame index)
  int64_t t_ns = 0;
  SE3 world_from_cam;
  PinholeCamera camera{1, 1, 1, 1, 0, 0};  // rectified intrinsics of `image`
  cv::Mat image;                           // CV_8UC3 BGR at camera size
  cv::Mat inv_depth;   // CV_32F inverse depth (1 / world units) on any grid; resampled to the image
  cv::Mat labels;      // CV_8U label map (any size; nearest-neighbour to the image), or empty
  cv::Mat valid_mask;  // CV_8U at camera size (non-zero = valid), or empty
  // CV_32F on any grid (nearest-neighbour to the image), or empty: how far the depth priors of
  // the views agreed there (slam::KeyframeResult::prior_support), for min_prior_support.
  cv::Mat prior_support;
};

struct SegmentedMapOptions {
  // Back-project every n-th pixel in each direction (1 = every pixel).
  int output_stride = 2;
  // Guided-filter upsampling (edges of the inverse depth follow the image's); false = bilinear.
  bool edge_aware_upsampling = true;
  int guided_radius = 4;         // pixels at image resolution
  double guided_epsilon = 1e-3;  // regularisation, image intensities in [0, 1]
  // Multi-view filter: the keyframes within this many positions before and after are checked,
  // and a pixel is kept when at least min_agreeing_views of them see the point at a depth within
  // max_relative_depth_difference of their own.
  int num_neighbours = 3;
  int min_agreeing_views = 2;
  double max_relative_depth_difference = 0.02;
  // Pixels with (upsampled) inverse depth at or below this are dropped.
  double min_inverse_depth = 1e-3;
  // Pixels deeper than this multiple of their keyframe's median depth are dropped: the far lumen
  // is dark and textureless, its inverse depth sits near the clamp and neighbouring keyframes
  // "agree" on it only because relative depth differences vanish far away.
  double max_depth_over_median = 2.5;
  // A pixel is kept only when some agreeing neighbour sees its point under at least this
  // triangulation angle (degrees, between the two camera centres): with less parallax its depth
  // comes from the depth prior (or the monocular smoothness) alone, and the neighbours agree
  // with it whatever its error. 0 = off. (Bench cao-1, RGB-D with the demo models, 3° against
  // off: one-sided Chamfer 0.53 against 0.61 mm, Hausdorff 5.3 against 6.9 mm, coverage 46
  // against 56%; bph-1 with the previous depth model: Chamfer 0.96 against 2.39 mm. With the
  // visibility test below, 3 → 2.5°: coverage within 1 mm 52.5/54.6/61.7/48.6/55.6/12.7 →
  // 53.4/55.0/62.1/51.1/55.8/16.4%, Hausdorff at most 4.58 mm on all six before and after; 2°
  // gave 54.5% on bph-1 and 21.3% on bph-sub but bph-sub's Hausdorff 5.01 mm.)
  double min_parallax_deg = 2.5;
  // Visibility test (free space), over the keyframes within this many positions before and
  // after (0 = off): a kept pixel's point is projected into each; one that sees the surface more
  // than visibility_tolerance (relative) farther away than the point says the point lies in front
  // of what it sees, i.e. in space it sees through (a free-space violation, as in visibility-based
  // depth-map fusion, Merrell et al. 2007), and the pixel is dropped when such neighbours
  // outnumber those that agree (max_relative_depth_difference). Beyond
  // occlusion_test_depth_over_median times the keyframe's median depth, neighbours that see the
  // surface nearer than the point (the point hidden behind it) count against it as well: down
  // the lumen, where the depth is least constrained, nearby views looking the same way rarely
  // have anything in front of the far wall. 0 = the occlusion side off. (`perseus bench` RGB-D,
  // off → 6 / 0.05 / 1.4, with min_parallax_deg 3: Hausdorff 2.95/3.17/2.69/4.76/5.77/4.12 →
  // 2.95/2.59/2.69/3.86/4.58/4.12 mm for 1.6–5.0% of the points, coverage within 1 mm down by
  // 0.1–0.4 points, segmentation precision up by 0–0.7. The worst points of bph-1 had been
  // 10–20% too near, those of bph-2 15% too deep; 1.3 in place of 1.4 changed nothing.)
  int visibility_neighbours = 6;
  double visibility_tolerance = 0.05;
  double occlusion_test_depth_over_median = 1.4;
  // Where a keyframe has prior_support, pixels where less than this share of the neighbouring
  // keyframes' depth priors agreed with the fused one are dropped (0.15: at least one of up to
  // six). Fused priors make neighbouring keyframes agree with one another whatever the priors'
  // error, and the multi-view test above with them; this keeps its evidence independent. 0 = off.
  // (`perseus bench` RGB-D with the demo models, fused priors: 0.15 against off, bph-2
  // segmentation precision 94.6 against 93.0%, Hausdorff 7.6 against 12.1 mm; 0.34 gave 97.3%
  // but halved the CAO tumour points.)
  double min_prior_support = 0.15;
  // Target pixels within this many pixels (image resolution, square neighbourhood) of a pixel of
  // label 0 are labelled 0: the points stay in the map, but the target clouds keep a margin
  // inside the label map's border, where a label map is least sure and where any error of the
  // geometry carries a point across. Borders between two target classes are kept. 0 = off.
  // (`perseus bench` RGB-D: of the target points that re-project outside the true target in
  // other keyframes, all lie within 7 px of it and 39% within 1.5 px.)
  int target_margin_px = 1;
  // A kept pixel needs at least this many kept pixels among the 8 output pixels around it in its
  // keyframe (0 = off, 8 = all): isolated survivors of the tests above are mostly lucky
  // agreements. (`perseus bench` RGB-D, 0 → 2: Hausdorff 3.18/2.76/2.70/4.39/8.26/11.19 →
  // 2.65/2.76/2.70/4.24/4.51/9.13 mm for 0.6–1.3% of the points, coverage within 1 mm down by
  // 0.2–1.6 points; docs/results.md, "Far depth held to the model, and no isolated points".)
  int min_kept_neighbours = 2;
  // A keyframe keeps its points only when they are at least this share of its output pixels
  // ((width / output_stride) × (height / output_stride)); 0 = off. Where nearly every pixel of a
  // keyframe fails the tests above (bph-sub's bladder, behind an exposure jump, with a depth
  // model 14–20% off under water) its geometry is wrong as a whole and the few that pass are
  // lucky. (`perseus bench` RGB-D, 0 → 0.005: bph-sub Hausdorff 9.13 → 3.40 mm, docs/results.md,
  // "Far depth held to the model, and no isolated points".)
  double min_keyframe_kept_share = 0.005;

  bool Check() const;
};

struct SegmentedMap {
  PointCloud all;                           // every kept point, colour from the image, label
  PointCloud target;                        // points with label > 0, coloured by class
  std::map<uint8_t, PointCloud> per_class;  // target points of each class
  int pixels_considered = 0;
  int pixels_kept = 0;
};

// Builds the map. Throws InputError for keyframes whose images, depths or masks are missing or
// of the wrong type, naming the keyframe.
SegmentedMap BuildSegmentedMap(const std::vector<MapKeyframe>& keyframes,
                               const std::vector<ClassInfo>& classes,
                               const SegmentedMapOptions& options = {});

// The keyframe's inverse depth at image resolution (the upsampling BuildSegmentedMap uses).
cv::Mat UpsampleInverseDepth(const MapKeyframe& keyframe, const SegmentedMapOptions& options);

// Applies a similarity to every point and normal (e.g. base_from_slam, into millimetres).
void TransformMap(const Sim3& to_from_map, SegmentedMap* map);
void TransformCloud(const Sim3& to_from_cloud, PointCloud* cloud);
// Applies each point's own keyframe's similarity (keyed by MapKeyframe::id), e.g. the robot
// registration with its scale drift (registration::ScaleDrift). Throws PreconditionError for a
// point whose keyframe has none.
void TransformMapPerKeyframe(const std::map<uint32_t, Sim3>& to_from_map, SegmentedMap* map);

// Writes map.ply, target.ply and, when there are several target classes, target_<name>.ply
// into `dir`, each atomically. Returns the paths written.
std::vector<std::string> WriteSegmentedMap(const std::string& dir, const SegmentedMap& map,
                                           const std::vector<ClassInfo>& classes);

}  // namespace perseus::mapping

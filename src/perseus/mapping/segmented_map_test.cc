#include "perseus/mapping/segmented_map.h"

#include <algorithm>
#include <filesystem>

#include <gtest/gtest.h>

#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus::mapping {
namespace {

// Keyframes looking down +z at the plane z = 10 (world units), sliding along x. The plane has a
// disc of label 1 (radius 2 around (1, 0)) and a disc of label 2 around (-2, 1).
constexpr double kPlaneZ = 10.0;

uint8_t LabelAt(double x, double y) {
  if (std::hypot(x - 1.0, y) < 2.0) return 1;
  if (std::hypot(x + 2.0, y - 1.0) < 1.0) return 2;
  return 0;
}

MapKeyframe MakeKeyframe(uint32_t id, double x_offset, int grid_stride = 8) {
  MapKeyframe kf;
  kf.id = id;
  kf.t_ns = id * 100'000'000LL;
  kf.camera = PinholeCamera(96, 96, 80, 80, 47.5, 47.5);
  kf.world_from_cam = SE3(Eigen::Quaterniond(Eigen::AngleAxisd(0.05 * x_offset, Vec3::UnitY())),
                          Vec3(x_offset, 0, 0));
  kf.image = cv::Mat(96, 96, CV_8UC3);
  kf.labels = cv::Mat(96, 96, CV_8U);
  const SE3 cam_from_world = kf.world_from_cam.Inverse();
  auto plane_hit = [&](double u, double v) {
    const Vec3 ray =
        kf.world_from_cam.rotation() *
        Vec3((u - kf.camera.cx()) / kf.camera.fx(), (v - kf.camera.cy()) / kf.camera.fy(), 1.0);
    const double s = (kPlaneZ - kf.world_from_cam.translation().z()) / ray.z();
    return Vec3(kf.world_from_cam.translation() + s * ray);
  };
  for (int v = 0; v < 96; ++v) {
    for (int u = 0; u < 96; ++u) {
      const Vec3 p = plane_hit(u, v);
      const int c = static_cast<int>(128 + 100 * std::sin(3 * p.x()) * std::cos(2 * p.y()));
      kf.image.at<cv::Vec3b>(v, u) = cv::Vec3b(c, c / 2, 255 - c);
      kf.labels.at<uint8_t>(v, u) = LabelAt(p.x(), p.y());
    }
  }
  // Exact inverse depth on the grid (grid pixel centres map to image pixel s (g + 0.5) − 0.5).
  const int gw = 96 / grid_stride;
  kf.inv_depth = cv::Mat(gw, gw, CV_32F);
  for (int gv = 0; gv < gw; ++gv) {
    for (int gu = 0; gu < gw; ++gu) {
      const double u = grid_stride * (gu + 0.5) - 0.5, v = grid_stride * (gv + 0.5) - 0.5;
      const Vec3 p_cam = cam_from_world * plane_hit(u, v);
      kf.inv_depth.at<float>(gv, gu) = static_cast<float>(1.0 / p_cam.z());
    }
  }
  return kf;
}

std::vector<MapKeyframe> MakeKeyframes(int n) {
  std::vector<MapKeyframe> kfs;
  for (int i = 0; i < n; ++i) kfs.push_back(MakeKeyframe(i, 0.3 * i));
  return kfs;
}

const std::vector<ClassInfo> kClasses = {{0, "wall", Color8(200, 200, 200)},
                                         {1, "left", Color8(255, 0, 0)},
                                         {2, "right", Color8(0, 0, 255)}};

TEST(SegmentedMap, DefaultOptionsAreValid) { EXPECT_TRUE(SegmentedMapOptions().Check()); }

TEST(SegmentedMap, PointsLieOnTheSurfaceAndCarryTheirLabels) {
  SegmentedMapOptions o;
  o.target_margin_px = 0;  // every label as given (the margin: the next test)
  const SegmentedMap map = BuildSegmentedMap(MakeKeyframes(6), kClasses, o);
  ASSERT_GT(map.all.size(), 6u * 48 * 48 / 2);  // most pixels survive the filter
  double worst = 0;
  int label_errors = 0;
  for (size_t i = 0; i < map.all.size(); ++i) {
    const Eigen::Vector3f& p = map.all.points[i];
    worst = std::max(worst, std::abs(p.z() - kPlaneZ));
    // Labels match the geometry away from the disc borders.
    const uint8_t truth = LabelAt(p.x(), p.y());
    const bool near_border = std::abs(std::hypot(p.x() - 1.0, p.y()) - 2.0) < 0.15 ||
                             std::abs(std::hypot(p.x() + 2.0, p.y() - 1.0) - 1.0) < 0.15;
    if (!near_border && map.all.labels[i] != truth) ++label_errors;
  }
  EXPECT_LT(worst, 0.02 * kPlaneZ);
  EXPECT_EQ(label_errors, 0);
  // Target points are the labelled ones, coloured by class.
  size_t targets = 0;
  for (uint8_t l : map.all.labels) targets += l > 0;
  EXPECT_EQ(map.target.size(), targets);
  ASSERT_EQ(map.per_class.count(1), 1u);
  EXPECT_EQ(map.per_class.at(1).colors.front(), Color8(255, 0, 0));
  EXPECT_EQ(map.per_class.at(1).size() + map.per_class.at(2).size(), targets);
  // Each point keeps its keyframe and pixel.
  EXPECT_EQ(map.all.keyframes.size(), map.all.size());
  EXPECT_LT(map.all.pixels.back(), 96u * 96u);
}

TEST(SegmentedMap, TargetCloudsKeepAMarginInsideTheLabelBorder) {
  SegmentedMapOptions none, two;
  none.target_margin_px = 0;
  two.target_margin_px = 2;
  const SegmentedMap a = BuildSegmentedMap(MakeKeyframes(6), kClasses, none);
  const SegmentedMap b = BuildSegmentedMap(MakeKeyframes(6), kClasses, two);
  // The same points, fewer of them target, and those at least ~2 px (0.25 units at the plane)
  // inside their disc.
  ASSERT_EQ(a.all.size(), b.all.size());
  EXPECT_LT(b.target.size(), a.target.size());
  EXPECT_GT(b.target.size(), a.target.size() / 2);
  double closest = 1e9;
  for (size_t i = 0; i < b.all.size(); ++i) {
    EXPECT_EQ(a.all.points[i], b.all.points[i]);
    const Eigen::Vector3f& p = b.all.points[i];
    if (b.all.labels[i] == 1) closest = std::min(closest, 2.0 - std::hypot(p.x() - 1.0, p.y()));
    if (b.all.labels[i] == 2)
      closest = std::min(closest, 1.0 - std::hypot(p.x() + 2.0, p.y() - 1.0));
    if (b.all.labels[i] != 0) {
      EXPECT_EQ(b.all.labels[i], a.all.labels[i]);
    }
  }
  EXPECT_GT(closest, 0.15);
  SegmentedMapOptions bad;
  bad.target_margin_px = -1;
  EXPECT_FALSE(bad.Check());
}

TEST(SegmentedMap, MultiViewFilterRemovesAnInconsistentKeyframe) {
  std::vector<MapKeyframe> kfs = MakeKeyframes(7);
  kfs[3].inv_depth *= 1.1f;  // keyframe 3 is 10% too close: disagrees with its neighbours
  const SegmentedMap map = BuildSegmentedMap(kfs, kClasses);
  size_t from_bad = 0, from_good = 0;
  for (uint32_t id : map.all.keyframes) (id == 3 ? from_bad : from_good)++;
  EXPECT_EQ(from_bad, 0u);
  EXPECT_GT(from_good, 5u * 48 * 48 / 2);

  SegmentedMapOptions lax;
  lax.min_agreeing_views = 0;
  const SegmentedMap unfiltered = BuildSegmentedMap(kfs, kClasses, lax);
  EXPECT_GT(unfiltered.all.size(), map.all.size());
}

// Where the views' depth priors disagreed (low prior support) the pixels are dropped on request,
// however well the fused depths agree; keyframes without support are unaffected.
TEST(SegmentedMap, PixelsWhosePriorsDisagreedAreDroppedOnRequest) {
  std::vector<MapKeyframe> kfs = MakeKeyframes(5);
  cv::Mat support(12, 12, CV_32F, cv::Scalar(1.0f));
  support(cv::Rect(0, 0, 6, 12)).setTo(0.2f);  // the left half of keyframe 2's grid
  kfs[2].prior_support = support;
  SegmentedMapOptions o;
  auto count_left_right = [&](const SegmentedMap& map, uint32_t id) {
    std::pair<size_t, size_t> n{0, 0};
    for (size_t i = 0; i < map.all.size(); ++i) {
      if (map.all.keyframes[i] != id) continue;
      (map.all.pixels[i] % 96 < 48 ? n.first : n.second)++;
    }
    return n;
  };
  const SegmentedMap all = BuildSegmentedMap(kfs, kClasses, o);  // off by default
  o.min_prior_support = 0.5;
  const SegmentedMap supported = BuildSegmentedMap(kfs, kClasses, o);
  const auto [left_all, right_all] = count_left_right(all, 2);
  const auto [left, right] = count_left_right(supported, 2);
  EXPECT_GT(left_all, 500u);
  EXPECT_EQ(left, 0u);
  EXPECT_EQ(right, right_all);
  EXPECT_EQ(count_left_right(supported, 1), count_left_right(all, 1));
  kfs[2].prior_support = cv::Mat(12, 12, CV_8U);
  EXPECT_THROW(BuildSegmentedMap(kfs, kClasses, o), Error);
}

// A pixel that passes every test amid pixels that all failed is dropped; a patch is kept.
TEST(SegmentedMap, IsolatedPointsAreDropped) {
  std::vector<MapKeyframe> kfs = MakeKeyframes(6);
  // Keyframe 2 sees only one pixel at (60, 60) and a 3×3 patch of output pixels (stride 2)
  // around (30, 30).
  kfs[2].valid_mask = cv::Mat::zeros(96, 96, CV_8U);
  kfs[2].valid_mask.at<uint8_t>(60, 60) = 255;
  kfs[2].valid_mask(cv::Rect(28, 28, 5, 5)).setTo(255);
  auto from_keyframe_2 = [&](const SegmentedMapOptions& o) {
    std::vector<uint32_t> pixels;
    const SegmentedMap map = BuildSegmentedMap(kfs, kClasses, o);
    for (size_t i = 0; i < map.all.size(); ++i)
      if (map.all.keyframes[i] == 2) pixels.push_back(map.all.pixels[i]);
    return pixels;
  };
  SegmentedMapOptions o;
  o.min_keyframe_kept_share = 0;  // 10 of 48 × 48 output pixels: below the default share
  o.min_kept_neighbours = 0;
  EXPECT_EQ(from_keyframe_2(o).size(), 10u);
  o.min_kept_neighbours = 2;  // the default
  const std::vector<uint32_t> kept = from_keyframe_2(o);
  EXPECT_EQ(kept.size(), 9u);
  EXPECT_EQ(std::count(kept.begin(), kept.end(), 60u * 96 + 60), 0);
  o.min_kept_neighbours = 8;  // only the patch's centre has all eight
  EXPECT_EQ(from_keyframe_2(o), std::vector<uint32_t>{30u * 96 + 30});
  // Keyframes seen whole lose nothing at the default (an image corner has three neighbours).
  SegmentedMapOptions off, on;
  off.min_kept_neighbours = 0;
  EXPECT_EQ(BuildSegmentedMap(MakeKeyframes(6), kClasses, off).all.size(),
            BuildSegmentedMap(MakeKeyframes(6), kClasses, on).all.size());
  o.min_kept_neighbours = 9;
  EXPECT_FALSE(o.Check());
}

// A keyframe of which almost nothing passes the tests keeps nothing.
TEST(SegmentedMap, KeyframesThatKeepAlmostNothingKeepNothing) {
  std::vector<MapKeyframe> kfs = MakeKeyframes(6);
  // Keyframe 2 sees a 20 × 20 pixel patch: 100 of its 48 × 48 output pixels, 4.3%.
  kfs[2].valid_mask = cv::Mat::zeros(96, 96, CV_8U);
  kfs[2].valid_mask(cv::Rect(40, 40, 20, 20)).setTo(255);
  auto count = [&](double share) {
    SegmentedMapOptions o;
    o.min_keyframe_kept_share = share;
    const SegmentedMap map = BuildSegmentedMap(kfs, kClasses, o);
    return std::count(map.all.keyframes.begin(), map.all.keyframes.end(), 2u);
  };
  EXPECT_EQ(count(0.0), 100);
  EXPECT_EQ(count(0.005), 100);  // the default
  EXPECT_EQ(count(0.05), 0);
  SegmentedMapOptions bad;
  bad.min_keyframe_kept_share = 1.5;
  EXPECT_FALSE(bad.Check());
}

TEST(SegmentedMap, FarPointsNearTheInverseDepthClampAreDropped) {
  std::vector<MapKeyframe> kfs = MakeKeyframes(3);
  // A dark far lumen: a corner of keyframe 1 at inverse depth 0.002 (depth 500, 50× the rest).
  kfs[1].inv_depth(cv::Rect(0, 0, 4, 4)).setTo(0.002f);
  SegmentedMapOptions lax;
  lax.min_agreeing_views = 0;  // only the depth cut can remove them
  lax.visibility_neighbours = 0;
  const SegmentedMap map = BuildSegmentedMap(kfs, kClasses, lax);
  float deepest = 0;
  for (const auto& p : map.all.points) deepest = std::max(deepest, p.z());
  EXPECT_LT(deepest, 6.5f * kPlaneZ);  // 6 × the median (the upsampled rim of the patch)
  lax.max_depth_over_median = 1e3;
  const SegmentedMap kept = BuildSegmentedMap(kfs, kClasses, lax);
  deepest = 0;
  for (const auto& p : kept.all.points) deepest = std::max(deepest, p.z());
  EXPECT_GT(deepest, 100.0f);
}

// Replaces a keyframe's depth, where its rays meet the plane within `radius` of (x, y), with the
// depth of a false surface at z = `z` there: a piece of wrong geometry that the keyframes given
// it agree on.
void AddFalsePatch(MapKeyframe* kf, double x, double y, double radius, double z,
                   int grid_stride = 8) {
  const SE3 cam_from_world = kf->world_from_cam.Inverse();
  for (int gv = 0; gv < kf->inv_depth.rows; ++gv) {
    for (int gu = 0; gu < kf->inv_depth.cols; ++gu) {
      const double u = grid_stride * (gu + 0.5) - 0.5, v = grid_stride * (gv + 0.5) - 0.5;
      const Vec3 ray =
          kf->world_from_cam.rotation() * Vec3((u - kf->camera.cx()) / kf->camera.fx(),
                                               (v - kf->camera.cy()) / kf->camera.fy(), 1.0);
      const Vec3 o = kf->world_from_cam.translation();
      const Vec3 on_plane = o + (kPlaneZ - o.z()) / ray.z() * ray;
      if (std::hypot(on_plane.x() - x, on_plane.y() - y) > radius) continue;
      const Vec3 on_patch = o + (z - o.z()) / ray.z() * ray;
      kf->inv_depth.at<float>(gv, gu) = static_cast<float>(1.0 / (cam_from_world * on_patch).z());
    }
  }
}

// Points of a false surface that three keyframes agree on (so the multi-view test passes) but
// that the ten others see through, or, far down, see in front of: the visibility test drops them
// and keeps the plane.
TEST(SegmentedMap, VisibilityTestDropsWhatOtherViewsSeeThroughOrPast) {
  for (const double patch_z : {8.0, 15.0}) {  // in front of the plane; 1.5 × its depth behind
    std::vector<MapKeyframe> kfs = MakeKeyframes(13);
    for (int k = 5; k <= 7; ++k) AddFalsePatch(&kfs[k], 1.8, 0.0, 2.0, patch_z);
    // Points on the false surface (the upsampling's smear at its rim lies in between).
    auto on_patch = [&](const SegmentedMap& map) {
      int n = 0;
      for (const auto& p : map.all.points) n += std::abs(p.z() - patch_z) < 0.02 * patch_z;
      return n;
    };
    SegmentedMapOptions on, off;
    on.min_parallax_deg = off.min_parallax_deg = 0;  // the visibility test alone
    off.visibility_neighbours = 0;
    const SegmentedMap unfiltered = BuildSegmentedMap(kfs, kClasses, off);
    ASSERT_GT(on_patch(unfiltered), 50) << "patch at z = " << patch_z;
    const SegmentedMap filtered = BuildSegmentedMap(kfs, kClasses, on);
    EXPECT_EQ(on_patch(filtered), 0) << "patch at z = " << patch_z;
    EXPECT_GT(filtered.all.size(), unfiltered.all.size() * 9 / 10) << "patch at z = " << patch_z;
    if (patch_z > kPlaneZ) {
      // Behind the surface only counts far down (here beyond 1.4 × the median depth).
      on.occlusion_test_depth_over_median = 0;
      EXPECT_EQ(on_patch(BuildSegmentedMap(kfs, kClasses, on)), on_patch(unfiltered));
    }
  }
  SegmentedMapOptions bad;
  bad.visibility_tolerance = 0;
  EXPECT_FALSE(bad.Check());
  bad = SegmentedMapOptions();
  bad.occlusion_test_depth_over_median = 0.9;
  EXPECT_FALSE(bad.Check());
}

// Depth that no neighbour triangulates (the camera barely moved) comes from the prior alone:
// the parallax test drops it, however well the neighbours agree.
TEST(SegmentedMap, PointsWithoutParallaxAreDroppedOnRequest) {
  SegmentedMapOptions o;
  o.min_parallax_deg = 3.0;  // neighbours 0.3–0.9 apart see the plane 10 away under 1.7–5.1°
  const size_t wide = BuildSegmentedMap(MakeKeyframes(6), kClasses, o).all.size();
  EXPECT_GT(wide, 6u * 48 * 48 / 3);
  std::vector<MapKeyframe> close;
  for (int i = 0; i < 6; ++i) close.push_back(MakeKeyframe(i, 0.03 * i));
  EXPECT_EQ(BuildSegmentedMap(close, kClasses, o).all.size(), 0u);
  o.min_parallax_deg = 0.0;
  EXPECT_GT(BuildSegmentedMap(close, kClasses, o).all.size(), 6u * 48 * 48 / 2);
}

TEST(SegmentedMap, DensityFollowsTheOutputStride) {
  SegmentedMapOptions dense;
  dense.output_stride = 1;
  SegmentedMapOptions sparse;
  sparse.output_stride = 4;
  const auto kfs = MakeKeyframes(4);
  const size_t n1 = BuildSegmentedMap(kfs, kClasses, dense).pixels_considered;
  const size_t n4 = BuildSegmentedMap(kfs, kClasses, sparse).pixels_considered;
  EXPECT_NEAR(static_cast<double>(n1) / n4, 16.0, 0.5);
}

TEST(SegmentedMap, TransformAndWriteFiles) {
  SegmentedMap map = BuildSegmentedMap(MakeKeyframes(4), kClasses);
  const Eigen::Vector3f before = map.all.points.front();
  TransformMap(Sim3(25.0, Mat3::Identity(), Vec3(1, 2, 3)), &map);
  EXPECT_TRUE(map.all.points.front().isApprox(25.0f * before + Eigen::Vector3f(1, 2, 3)));
  const std::string dir = testing::TempDir() + "/out";
  const auto written = WriteSegmentedMap(dir, map, kClasses);
  EXPECT_EQ(written.size(), 4u);  // map, target, target_left, target_right
  EXPECT_EQ(ReadPly(dir + "/target_left.ply").size(), map.per_class.at(1).size());
  EXPECT_EQ(ReadPly(dir + "/map.ply").pixels, map.all.pixels);
}

TEST(SegmentedMap, EachPointFollowsItsOwnKeyframesSimilarity) {
  SegmentedMap map = BuildSegmentedMap(MakeKeyframes(4), kClasses);
  const SegmentedMap before = map;
  std::map<uint32_t, Sim3> per_keyframe;
  for (uint32_t id = 0; id < 4; ++id) {
    per_keyframe[id] = Sim3(
        20.0 + id, Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * id, Vec3::UnitZ())), Vec3(id, 2, 3));
  }
  TransformMapPerKeyframe(per_keyframe, &map);
  for (const auto* clouds : {&map.all, &map.target, &map.per_class.at(2)}) {
    const PointCloud& b = clouds == &map.all      ? before.all
                          : clouds == &map.target ? before.target
                                                  : before.per_class.at(2);
    ASSERT_EQ(clouds->size(), b.size());
    for (size_t i = 0; i < b.size(); i += 97) {
      const Sim3& S = per_keyframe.at(b.keyframes[i]);
      EXPECT_TRUE(clouds->points[i].cast<double>().isApprox(S * b.points[i].cast<double>(), 1e-6))
          << "point " << i << " of keyframe " << b.keyframes[i];
    }
  }
  per_keyframe.erase(3);
  EXPECT_THROW(TransformMapPerKeyframe(per_keyframe, &map), PreconditionError);
}

TEST(SegmentedMap, BadKeyframesAreNamed) {
  std::vector<MapKeyframe> kfs = MakeKeyframes(2);
  kfs[1].inv_depth = cv::Mat();
  try {
    BuildSegmentedMap(kfs, kClasses);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("keyframe 1"), std::string::npos);
  }
}

}  // namespace
}  // namespace perseus::mapping

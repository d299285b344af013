#include "perseus/eval/segmentation_precision.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <memory>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "perseus/util/check.h"

namespace perseus::eval {

bool SegmentationPrecisionOptions::Check() const {
  return occlusion_abs >= 0 && occlusion_rel >= 0;
}

SegmentationPrecision ComputeSegmentationPrecision(const PointCloud& target,
                                                   const std::vector<KeyframeView>& keyframes,
                                                   const SegmentationPrecisionOptions& options) {
  PERSEUS_CHECK(options.Check(), "segmentation precision: invalid options");
  PERSEUS_CHECK(!target.empty(), "segmentation precision: the target cloud is empty");
  PERSEUS_CHECK(!keyframes.empty(), "segmentation precision: no keyframes");
  std::array<bool, 256> is_target{};
  if (options.target_labels.empty()) {
    is_target.fill(true);
    is_target[0] = false;
  } else {
    for (uint8_t l : options.target_labels) is_target[l] = true;
  }

  for (size_t k = 0; k < keyframes.size(); ++k) {
    const KeyframeView& kf = keyframes[k];
    PERSEUS_CHECK(kf.mask.type() == CV_8UC1 && kf.mask.cols == kf.camera.width() &&
                      kf.mask.rows == kf.camera.height(),
                  "keyframe {} (t = {} ns): expected a CV_8U mask of {}x{} px, found type {} of "
                  "{}x{}",
                  k, kf.t_ns, kf.camera.width(), kf.camera.height(), kf.mask.type(), kf.mask.cols,
                  kf.mask.rows);
    PERSEUS_CHECK(
        kf.depth.empty() || (kf.depth.type() == CV_32FC1 && kf.depth.size() == kf.mask.size()),
        "keyframe {} (t = {} ns): the depth map must be CV_32F of the mask's size", k, kf.t_ns);
  }

  const size_t n = target.size();
  const size_t nk = keyframes.size();
  std::vector<KeyframePrecision> per(nk);
  std::vector<int64_t> occluded(nk, 0);
  // Whether any keyframe counted the point (relaxed atomics: only ever set to 1).
  std::unique_ptr<std::atomic<uint8_t>[]> seen(new std::atomic<uint8_t>[n]);
  for (size_t i = 0; i < n; ++i) seen[i].store(0, std::memory_order_relaxed);
  tbb::parallel_for(size_t{0}, nk, [&](size_t k) {
    const KeyframeView& kf = keyframes[k];
    const SE3 cam_from_world = kf.world_from_cam.Inverse();
    const bool has_depth = !kf.depth.empty();
    KeyframePrecision& out = per[k];
    out.t_ns = kf.t_ns;
    for (size_t i = 0; i < n; ++i) {
      const Vec3 p = cam_from_world * target.points[i].cast<double>();
      if (p.z() <= 0) continue;
      Vec2 px;
      if (!kf.camera.Project(p, &px)) continue;
      const int u = static_cast<int>(std::lround(px.x()));
      const int v = static_cast<int>(std::lround(px.y()));
      if (u < 0 || v < 0 || u >= kf.mask.cols || v >= kf.mask.rows) continue;
      if (has_depth) {
        const float z = kf.depth.at<float>(v, u);
        if (!(z > 0) || p.z() > z + std::max(options.occlusion_abs, options.occlusion_rel * z)) {
          ++occluded[k];
          continue;
        }
      }
      ++out.counted;
      seen[i].store(1, std::memory_order_relaxed);
      if (is_target[kf.mask.at<uint8_t>(v, u)]) ++out.inside;
    }
  });

  SegmentationPrecision r;
  r.num_points = static_cast<int64_t>(n);
  r.per_keyframe = per;
  for (size_t k = 0; k < nk; ++k) {
    r.counted += per[k].counted;
    r.inside += per[k].inside;
    r.occluded += occluded[k];
  }
  for (size_t i = 0; i < n; ++i) r.points_never_seen += seen[i].load() == 0;
  PERSEUS_CHECK(r.counted > 0,
                "segmentation precision: none of the {} target points projects into any of the {} "
                "keyframes (are the poses in the frame of the target cloud, before placement in "
                "the CT?)",
                n, nk);
  r.precision = static_cast<double>(r.inside) / r.counted;
  return r;
}

}  // namespace perseus::eval

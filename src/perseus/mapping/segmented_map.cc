#include "perseus/mapping/segmented_map.h"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/edge_filter.hpp>

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/statistics.h"

namespace perseus::mapping {

bool SegmentedMapOptions::Check() const {
  return output_stride >= 1 && guided_radius >= 1 && guided_epsilon > 0 && num_neighbours >= 0 &&
         min_agreeing_views >= 0 && min_agreeing_views <= 2 * num_neighbours &&
         max_relative_depth_difference > 0 && min_inverse_depth >= 0 &&
         max_depth_over_median > 1.0 && min_parallax_deg >= 0 && min_parallax_deg < 90 &&
         min_prior_support >= 0 && min_prior_support <= 1 && target_margin_px >= 0 &&
         min_kept_neighbours >= 0 && min_kept_neighbours <= 8 && min_keyframe_kept_share >= 0 &&
         min_keyframe_kept_share <= 1 && visibility_neighbours >= 0 && visibility_tolerance > 0 &&
         (occlusion_test_depth_over_median == 0 || occlusion_test_depth_over_median > 1.0);
}

namespace {

void CheckKeyframe(const MapKeyframe& kf) {
  const int w = kf.camera.width(), h = kf.camera.height();
  PERSEUS_CHECK(!kf.image.empty() && kf.image.type() == CV_8UC3,
                "map: keyframe {}: expected a BGR 8-bit image", kf.id);
  PERSEUS_CHECK(kf.image.cols == w && kf.image.rows == h,
                "map: keyframe {}: image is {}x{} but its camera is {}x{}", kf.id, kf.image.cols,
                kf.image.rows, w, h);
  PERSEUS_CHECK(!kf.inv_depth.empty() && kf.inv_depth.type() == CV_32F,
                "map: keyframe {}: expected a CV_32F inverse depth map", kf.id);
  PERSEUS_CHECK(kf.labels.empty() || kf.labels.type() == CV_8U,
                "map: keyframe {}: label map must be CV_8U", kf.id);
  PERSEUS_CHECK(kf.valid_mask.empty() || (kf.valid_mask.type() == CV_8U &&
                                          kf.valid_mask.cols == w && kf.valid_mask.rows == h),
                "map: keyframe {}: valid mask must be CV_8U at the image size", kf.id);
  PERSEUS_CHECK(kf.prior_support.empty() || kf.prior_support.type() == CV_32F,
                "map: keyframe {}: prior support must be CV_32F", kf.id);
}

// The median of the positive values of a CV_32F map (0 when there are none).
float MedianPositive(const cv::Mat& depth) {
  std::vector<float> valid;
  valid.reserve(depth.total());
  for (auto it = depth.begin<float>(); it != depth.end<float>(); ++it) {
    if (*it > 0) valid.push_back(*it);
  }
  return Median(std::move(valid));
}

// Depth (not inverse) at image resolution, 0 where invalid.
cv::Mat DepthAtImage(const MapKeyframe& kf, const SegmentedMapOptions& options) {
  cv::Mat inv = UpsampleInverseDepth(kf, options);
  cv::Mat depth(inv.size(), CV_32F);
  for (int v = 0; v < inv.rows; ++v) {
    const float* src = inv.ptr<float>(v);
    float* dst = depth.ptr<float>(v);
    const uint8_t* valid = kf.valid_mask.empty() ? nullptr : kf.valid_mask.ptr<uint8_t>(v);
    for (int u = 0; u < inv.cols; ++u) {
      const bool ok = std::isfinite(src[u]) && src[u] > options.min_inverse_depth &&
                      (valid == nullptr || valid[u] != 0);
      dst[u] = ok ? 1.0f / src[u] : 0.0f;
    }
  }
  if (!kf.prior_support.empty() && options.min_prior_support > 0) {
    cv::Mat support;
    cv::resize(kf.prior_support, support, depth.size(), 0, 0, cv::INTER_NEAREST);
    depth.setTo(0.0f, support < static_cast<float>(options.min_prior_support));
  }
  const float median = MedianPositive(depth);
  if (median > 0)
    depth.setTo(0.0f, depth > static_cast<float>(options.max_depth_over_median) * median);
  return depth;
}

// Keeps the entries of `v` whose `keep` flag is set, in order.
template <typename T>
void KeepFlagged(const std::vector<bool>& keep, std::vector<T>* v) {
  if (v->empty()) return;
  size_t out = 0;
  for (size_t i = 0; i < v->size(); ++i)
    if (keep[i]) (*v)[out++] = (*v)[i];
  v->resize(out);
}

// Drops the points of one keyframe's cloud with fewer than `min_neighbours` kept points among
// the 8 output pixels around theirs (`stride` apart): what survives the multi-view test alone,
// amid pixels that all failed it, is a lucky agreement more often than a surface.
void RemoveIsolatedPoints(int width, int height, int stride, int min_neighbours,
                          PointCloud* cloud) {
  if (min_neighbours <= 0 || cloud->empty()) return;
  const int gw = (width + stride - 1) / stride, gh = (height + stride - 1) / stride;
  std::vector<uint8_t> kept(static_cast<size_t>(gw) * gh, 0);
  auto cell = [&](uint32_t pixel, int* gu, int* gv) {
    *gu = static_cast<int>(pixel % static_cast<uint32_t>(width)) / stride;
    *gv = static_cast<int>(pixel / static_cast<uint32_t>(width)) / stride;
  };
  for (uint32_t pixel : cloud->pixels) {
    int gu, gv;
    cell(pixel, &gu, &gv);
    kept[static_cast<size_t>(gv) * gw + gu] = 1;
  }
  std::vector<bool> keep(cloud->size());
  for (size_t i = 0; i < cloud->size(); ++i) {
    int gu, gv;
    cell(cloud->pixels[i], &gu, &gv);
    int neighbours = 0;
    for (int dv = -1; dv <= 1; ++dv)
      for (int du = -1; du <= 1; ++du) {
        const int u = gu + du, v = gv + dv;
        if ((du != 0 || dv != 0) && u >= 0 && v >= 0 && u < gw && v < gh)
          neighbours += kept[static_cast<size_t>(v) * gw + u];
      }
    keep[i] = neighbours >= min_neighbours;
  }
  KeepFlagged(keep, &cloud->points);
  KeepFlagged(keep, &cloud->colors);
  KeepFlagged(keep, &cloud->labels);
  KeepFlagged(keep, &cloud->confidences);
  KeepFlagged(keep, &cloud->keyframes);
  KeepFlagged(keep, &cloud->pixels);
  KeepFlagged(keep, &cloud->normals);
}

}  // namespace

cv::Mat UpsampleInverseDepth(const MapKeyframe& kf, const SegmentedMapOptions& options) {
  const cv::Size size(kf.camera.width(), kf.camera.height());
  cv::Mat up;
  // cv::resize aligns pixel centres ((x + 0.5) scaling), as the grid camera does.
  cv::resize(kf.inv_depth, up, size, 0, 0, cv::INTER_LINEAR);
  if (!options.edge_aware_upsampling) return up;
  cv::Mat gray;
  cv::cvtColor(kf.image, gray, cv::COLOR_BGR2GRAY);
  gray.convertTo(gray, CV_32F, 1.0 / 255.0);
  cv::Mat filtered;
  cv::ximgproc::guidedFilter(gray, up, filtered, options.guided_radius, options.guided_epsilon);
  return filtered;
}

SegmentedMap BuildSegmentedMap(const std::vector<MapKeyframe>& keyframes,
                               const std::vector<ClassInfo>& classes,
                               const SegmentedMapOptions& options) {
  PERSEUS_REQUIRE(options.Check());
  for (const MapKeyframe& kf : keyframes) CheckKeyframe(kf);
  const int n = static_cast<int>(keyframes.size());

  std::vector<cv::Mat> depth(n);
  std::vector<float> median_depth(n);
  std::vector<SE3> cam_from_world(n);
  tbb::parallel_for(0, n, [&](int k) {
    depth[k] = DepthAtImage(keyframes[k], options);
    median_depth[k] = MedianPositive(depth[k]);
    cam_from_world[k] = keyframes[k].world_from_cam.Inverse();
  });

  // The depth keyframe m sees where p_world projects (0: outside its image or invalid there),
  // and p_world's depth in m.
  auto depth_in = [&](int m, const Vec3& p_world, double* z) -> float {
    const Vec3 q = cam_from_world[m] * p_world;
    *z = q.z();
    if (q.z() <= 0) return 0.0f;
    const PinholeCamera& cm = keyframes[m].camera;
    const int um = static_cast<int>(std::lround(cm.fx() * q.x() / q.z() + cm.cx()));
    const int vm = static_cast<int>(std::lround(cm.fy() * q.y() / q.z() + cm.cy()));
    if (um < 0 || vm < 0 || um >= cm.width() || vm >= cm.height()) return 0.0f;
    return depth[m].at<float>(vm, um);
  };
  // Whether a neighbour that sees depth dm agrees with a point at depth qz in its camera.
  auto agrees = [&](double qz, float dm) {
    return std::abs(qz - dm) <= options.max_relative_depth_difference * dm;
  };

  std::map<uint8_t, Color8> class_color;
  for (const ClassInfo& c : classes) class_color[c.label] = c.color;

  // Each keyframe's points, then concatenated in keyframe order (deterministic).
  std::vector<PointCloud> per_kf(n);
  std::vector<int> considered(n, 0);
  tbb::parallel_for(0, n, [&](int k) {
    const MapKeyframe& kf = keyframes[k];
    const PinholeCamera& cam = kf.camera;
    cv::Mat labels;
    if (!kf.labels.empty()) {
      cv::resize(kf.labels, labels, kf.image.size(), 0, 0, cv::INTER_NEAREST);
      if (options.target_margin_px > 0) {
        // Erode "any target" (outside the image counts as target: the border is not label 0).
        const int m = options.target_margin_px;
        cv::Mat inner;
        cv::erode(labels > 0, inner,
                  cv::getStructuringElement(cv::MORPH_RECT, {2 * m + 1, 2 * m + 1}),
                  cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(255));
        labels.setTo(0, inner == 0);
      }
    }
    const double cos_min_parallax = std::cos(options.min_parallax_deg * M_PI / 180.0);
    const int lo = std::max(0, k - options.num_neighbours);
    const int hi = std::min(n - 1, k + options.num_neighbours);
    const int agreement_window = options.min_agreeing_views > 0 ? options.num_neighbours : 0;
    const int window = std::max(agreement_window, options.visibility_neighbours);
    PointCloud& out = per_kf[k];
    for (int v = 0; v < cam.height(); v += options.output_stride) {
      const float* d_row = depth[k].ptr<float>(v);
      for (int u = 0; u < cam.width(); u += options.output_stride) {
        const float d = d_row[u];
        if (d <= 0) continue;
        ++considered[k];
        const Vec3 p_cam(d * (u - cam.cx()) / cam.fx(), d * (v - cam.cy()) / cam.fy(), d);
        const Vec3 p_world = kf.world_from_cam * p_cam;
        // One pass over the neighbours, nearest first, each projected once: the multi-view test
        // (agreeing views within num_neighbours, and the widest angle among them) and the
        // visibility test (SegmentedMapOptions::visibility_neighbours: views within that many
        // that see through the point, or, far down the lumen, something in front of it, must
        // not outnumber the agreeing ones there).
        const bool far = options.occlusion_test_depth_over_median > 0 && median_depth[k] > 0 &&
                         d > options.occlusion_test_depth_over_median * median_depth[k];
        int agree = 0, visible_agree = 0, against = 0;
        double min_cos_parallax = 1.0;  // cosine of the widest agreeing triangulation angle
        const Vec3 ray_k = (p_world - kf.world_from_cam.translation()).normalized();
        auto multi_view_ok = [&] {
          return agree >= options.min_agreeing_views &&
                 !(options.min_parallax_deg > 0 && options.min_agreeing_views > 0 &&
                   min_cos_parallax > cos_min_parallax);
        };
        for (int off = 1; off <= window; ++off) {
          for (const int m : {k - off, k + off}) {
            if (m < 0 || m >= n) continue;
            double qz;
            const float dm = depth_in(m, p_world, &qz);
            if (dm <= 0) continue;
            if (agrees(qz, dm)) {
              if (off <= agreement_window) {
                ++agree;
                const Vec3 ray_m =
                    (p_world - keyframes[m].world_from_cam.translation()).normalized();
                min_cos_parallax = std::min(min_cos_parallax, ray_k.dot(ray_m));
              }
              if (off <= options.visibility_neighbours) ++visible_agree;
            } else if (off <= options.visibility_neighbours &&
                       (qz < (1.0 - options.visibility_tolerance) * dm ||
                        (far && qz > (1.0 + options.visibility_tolerance) * dm))) {
              ++against;
            }
          }
          if (off == agreement_window && !multi_view_ok()) break;  // rejected already
        }
        if (!multi_view_ok() || against > visible_agree) continue;
        const cv::Vec3b bgr = kf.image.at<cv::Vec3b>(v, u);
        out.points.push_back(p_world.cast<float>());
        out.colors.push_back(Color8(bgr[2], bgr[1], bgr[0]));
        out.labels.push_back(labels.empty() ? 0 : labels.at<uint8_t>(v, u));
        const int neighbours = hi - lo;
        out.confidences.push_back(neighbours > 0 ? static_cast<float>(agree) / neighbours : 1.f);
        out.keyframes.push_back(kf.id);
        out.pixels.push_back(static_cast<uint32_t>(v * cam.width() + u));
      }
    }
    RemoveIsolatedPoints(cam.width(), cam.height(), options.output_stride,
                         options.min_kept_neighbours, &out);
    const int s = options.output_stride;
    const double output_pixels = static_cast<double>((cam.width() + s - 1) / s) *
                                 static_cast<double>((cam.height() + s - 1) / s);
    if (static_cast<double>(out.size()) < options.min_keyframe_kept_share * output_pixels)
      out = PointCloud();
  });

  SegmentedMap map;
  size_t total = 0;
  for (const PointCloud& c : per_kf) total += c.size();
  map.all.points.reserve(total);
  for (int k = 0; k < n; ++k) {
    map.all.Append(per_kf[k]);
    map.pixels_considered += considered[k];
  }
  map.pixels_kept = static_cast<int>(map.all.size());
  for (size_t i = 0; i < map.all.size(); ++i) {
    const uint8_t label = map.all.labels[i];
    if (label == 0) continue;
    auto it = class_color.find(label);
    const Color8 color = it != class_color.end() ? it->second : Color8(255, 0, 255);
    for (PointCloud* c : {&map.target, &map.per_class[label]}) {
      c->points.push_back(map.all.points[i]);
      c->colors.push_back(color);
      c->labels.push_back(label);
      c->confidences.push_back(map.all.confidences[i]);
      c->keyframes.push_back(map.all.keyframes[i]);
      c->pixels.push_back(map.all.pixels[i]);
    }
  }
  return map;
}

void TransformCloud(const Sim3& to_from_cloud, PointCloud* cloud) {
  const Eigen::Matrix3f R = to_from_cloud.rotation_matrix().cast<float>();
  const Eigen::Matrix3f sR = static_cast<float>(to_from_cloud.scale()) * R;
  const Eigen::Vector3f t = to_from_cloud.translation().cast<float>();
  for (auto& p : cloud->points) p = sR * p + t;
  for (auto& nrm : cloud->normals) nrm = R * nrm;
}

void TransformMap(const Sim3& to_from_map, SegmentedMap* map) {
  TransformCloud(to_from_map, &map->all);
  TransformCloud(to_from_map, &map->target);
  for (auto& [label, cloud] : map->per_class) TransformCloud(to_from_map, &cloud);
}

namespace {

void TransformCloudPerKeyframe(const std::map<uint32_t, Sim3>& to_from_map, PointCloud* cloud) {
  PERSEUS_REQUIRE(cloud->keyframes.size() == cloud->points.size(),
                  "the cloud's points do not carry their keyframes");
  const bool with_normals = cloud->normals.size() == cloud->points.size();
  uint32_t current = 0;
  const Sim3* S = nullptr;
  for (size_t i = 0; i < cloud->points.size(); ++i) {
    if (S == nullptr || cloud->keyframes[i] != current) {
      current = cloud->keyframes[i];
      const auto it = to_from_map.find(current);
      PERSEUS_REQUIRE(it != to_from_map.end(), "no similarity for keyframe {}", current);
      S = &it->second;
    }
    cloud->points[i] = (*S * cloud->points[i].cast<double>()).cast<float>();
    if (with_normals) {
      cloud->normals[i] = (S->rotation() * cloud->normals[i].cast<double>()).cast<float>();
    }
  }
}

}  // namespace

void TransformMapPerKeyframe(const std::map<uint32_t, Sim3>& to_from_map, SegmentedMap* map) {
  TransformCloudPerKeyframe(to_from_map, &map->all);
  TransformCloudPerKeyframe(to_from_map, &map->target);
  for (auto& [label, cloud] : map->per_class) TransformCloudPerKeyframe(to_from_map, &cloud);
}

std::vector<std::string> WriteSegmentedMap(const std::string& dir, const SegmentedMap& map,
                                           const std::vector<ClassInfo>& classes) {
  EnsureWritableDirectory(dir);
  std::vector<std::string> written;
  WritePly(dir + "/map.ply", map.all);
  written.push_back(dir + "/map.ply");
  WritePly(dir + "/target.ply", map.target);
  written.push_back(dir + "/target.ply");
  int target_classes = 0;
  for (const ClassInfo& c : classes) target_classes += c.label > 0;
  if (target_classes > 1) {
    for (const ClassInfo& c : classes) {
      if (c.label == 0) continue;
      auto it = map.per_class.find(c.label);
      const std::string path = dir + "/target_" + c.name + ".ply";
      WritePly(path, it != map.per_class.end() ? it->second : PointCloud{});
      written.push_back(path);
    }
  }
  return written;
}

}  // namespace perseus::mapping

#include "perseus/slam/slam.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <map>
#include <mutex>
#include <numeric>
#include <thread>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "perseus/util/bounded_queue.h"
#include "perseus/util/check.h"
#include "perseus/util/logging.h"
#include "perseus/util/statistics.h"
#include "perseus/util/timer.h"

namespace perseus::slam {
namespace {

// ---- Keyframe store -------------------------------------------------------------------------

struct Keyframe {
  int64_t id = 0;
  int64_t t_ns = 0;
  int frame_index = 0;
  int segment = 0;
  cv::Mat image;
  cv::Mat valid;
  cv::Mat valid_cells;  // CellsWithValidPixels(valid): grid cells with a valid pixel
  CorrespondenceFrame corr;
  PhotometricImage photo;  // empty pixels when the photometric term is off
  SE3 world_from_cam;
  std::vector<float> inv_depth;
  std::vector<float> prior;  // empty: none; entries ≤ 0: missing
  // Share of the neighbours' priors that agree with the fused prior, per cell, from the last
  // global BA round (empty: not fused). See KeyframeResult::prior_support.
  std::vector<float> prior_support;
  // Known camera position (internal units) for Slam::RefineWithPositions; weight 0: none.
  Vec3 position_prior = Vec3::Zero();
  double position_weight = 0;
};

// A tracked frame that is not (or no longer) a keyframe, kept for the trajectory filler.
struct FrameRecord {
  int64_t t_ns = 0;
  int index = 0;
  int segment = 0;
  bool lost = false;
  cv::Mat gray;         // working resolution, for motion-only refinement
  int64_t ref_id = -1;  // keyframe it was tracked against, and its pose relative to it then
  SE3 ref_from_cam;
};

// ---- Factor graph ---------------------------------------------------------------------------

struct Edge {
  int64_t i = 0, j = 0;  // keyframe ids
  EdgeMeasurement m;
  int age = 0;  // updates since it was created
  bool measured = false;
};

double MedianOf(std::vector<float> v) { return Median(std::move(v), 1.0f); }

// Per grid cell, non-zero where the cell has a valid pixel (empty when every pixel is valid).
cv::Mat CellsWithValidPixels(const cv::Mat& valid, const GridCamera& grid) {
  cv::Mat cells;
  if (!valid.empty())
    cv::resize(valid, cells, cv::Size(grid.width, grid.height), 0, 0, cv::INTER_AREA);
  return cells;
}

}  // namespace

bool SlamOptions::Check() const {
  return stride > 0 && correspondence.Check() && motion_threshold > 0 && warmup_keyframes >= 2 &&
         window >= 3 && forced_neighbours >= 1 && updates_per_keyframe >= 1 && ba_iterations >= 1 &&
         frontend_ba.Check() && backend_ba.Check() && prior_weight >= 0 &&
         prior_scale_freedom >= 0 && prior_scale_freedom <= 1 && prior_fusion_neighbours >= 0 &&
         queue_capacity > 0 && max_lost_before_restart >= 1 && finish_threads >= 1 &&
         frontend_threads >= 1 && backend_light_falloff_gamma >= 0 &&
         photometric_dark_level_rgb >= 0 && photometric_dark_level_rgb <= 255 &&
         measured_prior.Check();
}

SlamOptions SlamOptions::ForPriorKind() const {
  SlamOptions o = *this;
  if (prior_kind == DepthPriorKind::kMeasured) {
    o.photometric_in_frontend = measured_prior.photometric_in_frontend;
    o.correspondence.dark_level = measured_prior.dark_level;
    o.prior_scale_freedom = measured_prior.prior_scale_freedom;
  }
  return o;
}

class Slam::Impl {
 public:
  Impl(const PinholeCamera& camera, const SlamOptions& options)
      : opt_(options.ForPriorKind()),
        input_w_(camera.width()),
        input_h_(camera.height()),
        grid_(GridCamera::FromInput(camera.width(), camera.height(), camera.fx(), camera.fy(),
                                    camera.cx(), camera.cy(), options.stride)),
        estimator_(CreateFlowCorrespondence(grid_, options.correspondence)),
        tracker_(CreateFlowCorrespondence(grid_, options.correspondence)) {
    PERSEUS_CHECK(options.Check(), "slam: invalid options");
    PERSEUS_CHECK(!camera.has_distortion(), "slam: the SLAM camera must be an ideal pinhole");
    if (opt_.threaded) {
      queue_ = std::make_unique<BoundedQueue<SlamFrame>>(opt_.queue_capacity);
      worker_ = std::thread([this] {
        while (auto f = queue_->Pop()) Process(std::move(*f));
      });
    }
  }

  ~Impl() {
    if (worker_.joinable()) {
      queue_->Shutdown();
      worker_.join();
    }
  }

  void Track(SlamFrame frame) {
    PERSEUS_CHECK(!finished_, "slam: Track() after Finish()");
    if (queue_) {
      queue_->Push(std::move(frame));
    } else {
      Process(std::move(frame));
    }
  }

  void Finish(const Slam::StepProgress& progress) {
    PERSEUS_CHECK(!finished_, "slam: Finish() called twice");
    if (worker_.joinable()) {
      queue_->Shutdown();
      worker_.join();
    }
    finished_ = true;
    Stopwatch watch;
    Steps steps{progress, (opt_.global_ba ? GlobalBASteps(opt_.backend_rounds, false) : 0) + 1};
    if (opt_.global_ba) GlobalBA(opt_.backend_rounds, /*solve_first=*/false, &steps);
    timing_.global_ba_s = watch.ElapsedSeconds();
    watch.Restart();
    FillTrajectory();
    steps.Done();
    timing_.filler_s = watch.ElapsedSeconds();
  }

  void RefineWithPositions(const std::vector<KnownPosition>& positions,
                           const PositionRefinementOptions& o, const Slam::StepProgress& progress) {
    PERSEUS_CHECK(finished_, "slam: RefineWithPositions() before Finish()");
    PERSEUS_CHECK(o.Check(), "slam: invalid position refinement options");
    Stopwatch watch;
    int with_position = 0;
    for (const KnownPosition& k : positions) {
      PERSEUS_CHECK(k.position.allFinite() && std::isfinite(k.sigma) && k.sigma > 0,
                    "slam: a known position at t = {} ns is not finite or has σ ≤ 0", k.t_ns);
      // σ in internal units; BA's cost is o.information_scale times a log-likelihood.
      const double sigma = k.sigma / scale_;
      for (auto& kf : keyframes_)
        if (kf->t_ns == k.t_ns) {
          kf->position_prior = k.position / scale_;
          kf->position_weight = o.information_scale / (sigma * sigma);
          ++with_position;
        }
    }
    PERSEUS_LOG_DEBUG("slam: refining with {} of {} keyframes' positions", with_position,
                      keyframes_.size());
    const double freedom = opt_.prior_scale_freedom;
    opt_.prior_scale_freedom = o.prior_scale_freedom;
    Steps steps{progress, GlobalBASteps(o.rounds, true) + 1};
    GlobalBA(o.rounds, /*solve_first=*/true, &steps);
    opt_.prior_scale_freedom = freedom;
    for (auto& kf : keyframes_) kf->position_weight = 0;
    FillTrajectory();
    steps.Done();
    timing_.refine_s += watch.ElapsedSeconds();
  }

  Trajectory trajectory() const { return Trajectory(trajectory_); }

  std::vector<KeyframeResult> keyframes() const {
    std::vector<KeyframeResult> out;
    for (const auto& kf : keyframes_) {
      KeyframeResult r;
      r.t_ns = kf->t_ns;
      r.frame_index = kf->frame_index;
      r.segment = kf->segment;
      r.world_from_cam = Scaled(kf->world_from_cam);
      r.inv_depth = cv::Mat(grid_.height, grid_.width, CV_32F);
      for (int p = 0; p < grid_.size(); ++p)
        r.inv_depth.at<float>(p) = static_cast<float>(kf->inv_depth[p] / scale_);
      if (!kf->prior_support.empty())
        r.prior_support =
            cv::Mat(grid_.height, grid_.width, CV_32F, kf->prior_support.data()).clone();
      r.image = kf->image;
      r.valid = kf->valid;
      out.push_back(std::move(r));
    }
    return out;
  }

  const std::vector<FrameResult>& frame_results() const { return results_; }
  const SlamTiming& timing() const { return timing_; }
  double scale_mm() const { return scale_; }
  bool metric() const { return metric_; }
  int num_restarts() const { return restarts_; }
  const GridCamera& grid() const { return grid_; }

 private:
  SE3 Scaled(const SE3& T) const { return SE3(T.rotation(), T.translation() * scale_); }

  // ---- Frontend -----------------------------------------------------------------------------

  void Process(SlamFrame frame) {
    Stopwatch watch;
    PERSEUS_CHECK(frame.image.cols == input_w_ && frame.image.rows == input_h_,
                  "slam: frame is {}x{}, the camera is {}x{}", frame.image.cols, frame.image.rows,
                  input_w_, input_h_);
    PERSEUS_CHECK(results_.empty() || frame.t_ns > results_.back().t_ns,
                  "slam: timestamps must increase ({} after {})", frame.t_ns,
                  results_.empty() ? 0 : results_.back().t_ns);
    FrameResult res;
    res.t_ns = frame.t_ns;
    const int index = static_cast<int>(results_.size());
    CorrespondenceFrame corr =
        MakeCorrespondenceFrame(frame.image, frame.valid, grid_, opt_.correspondence);
    const double energy = cv::mean(corr.grad_x2)[0] + cv::mean(corr.grad_y2)[0];
    FrameRecord rec;
    rec.t_ns = frame.t_ns;
    rec.index = index;
    rec.segment = segment_;
    if (energy < opt_.min_gradient_energy) {
      MarkLost(&res, "no image structure (black or blurred)");
    } else if (SegmentKeyframes() == 0) {
      const Keyframe* kf =
          AddKeyframe(frame, std::move(corr), index,
                      keyframes_.empty() ? SE3() : keyframes_.back()->world_from_cam);
      have_last_ = have_velocity_ = false;
      Remember(kf->world_from_cam);
      res.keyframe = true;
      res.confident_fraction = 1.0;
    } else {
      const Keyframe& last = *keyframes_.back();
      double conf = 0;
      const SE3 pose = TrackFrame(last, corr, &res.flow_px, &conf);
      res.confident_fraction = conf;
      if (conf < opt_.min_confident_fraction) {
        MarkLost(&res, "too few confident correspondences to the last keyframe");
      } else if (res.flow_px < opt_.motion_threshold && conf >= opt_.keyframe_confidence) {
        rec.gray = corr.gray;
        rec.ref_id = last.id;
        rec.ref_from_cam = last.world_from_cam.Inverse() * pose;
        lost_in_row_ = 0;
        Remember(pose);
      } else {
        const double kconf = NewKeyframe(frame, std::move(corr), index, pose);
        if (kconf < opt_.min_confident_fraction) {
          res.confident_fraction = kconf;
          MarkLost(&res, "new keyframe without confident correspondences");
        } else {
          res.keyframe = true;
          lost_in_row_ = 0;
          Remember(keyframes_.back()->world_from_cam);
        }
      }
    }
    rec.lost = res.status == TrackingStatus::kLost;
    if (!res.keyframe) frames_.push_back(std::move(rec));
    res.time_ms = watch.ElapsedMs();
    timing_.frontend_s += res.time_ms * 1e-3;
    ++timing_.frames;
    results_.push_back(res);
  }

  void MarkLost(FrameResult* res, const char* reason) {
    res->status = TrackingStatus::kLost;
    res->reason = reason;
    if (++lost_in_row_ >= opt_.max_lost_before_restart && SegmentKeyframes() > 0) {
      PERSEUS_LOG_WARN("slam: {} frames lost in a row, starting map segment {}", lost_in_row_,
                       segment_ + 1);
      ++segment_;
      ++restarts_;
      have_velocity_ = false;
      lost_in_row_ = 0;
    }
  }

  int SegmentKeyframes() const {
    int n = 0;
    for (const auto& kf : keyframes_) n += kf->segment == segment_;
    return n;
  }

  void Remember(const SE3& pose) {
    prev_pose_ = last_pose_;
    last_pose_ = pose;
    have_velocity_ = have_last_;
    have_last_ = true;
  }

  // Frame-to-keyframe tracking: predicts the pose (constant velocity), measures the edge
  // keyframe→frame with the geometry-guided flow and refines the pose by motion-only BA.
  // Outputs the mean measured flow (grid px, the motion filter's magnitude) and the confident
  // fraction.
  SE3 TrackFrame(const Keyframe& kf, const CorrespondenceFrame& corr, double* flow_px,
                 double* confident) {
    SE3 pose = kf.world_from_cam;
    if (have_velocity_) {
      pose = last_pose_ * (prev_pose_.Inverse() * last_pose_);
    } else if (have_last_) {
      pose = last_pose_;
    }
    SE3 kf_pose = kf.world_from_cam;
    std::vector<float> depth = kf.inv_depth, dummy(grid_.size(), 1.0f);
    EdgeMeasurement m;
    // Each search starts from the last one against this keyframe (the previous pass, else the
    // previous frame): consecutive frames' predictions err alike, and on texture-poor tissue the
    // residual search from zero loses them (bph-1 RGB: 45 frames lost and 3 restarts from zero,
    // none warm).
    if (kf.id != track_flow_keyframe_) {
      track_flow_.Clear();
      track_flow_keyframe_ = kf.id;
    }
    for (int pass = 0; pass < opt_.tracking_passes; ++pass) {
      m = tracker_->Estimate(kf.corr, corr, kf.world_from_cam, pose, kf.inv_depth.data(),
                             &track_flow_);
      *confident = m.confident_fraction;
      if (m.confident_fraction < opt_.min_confident_fraction) {
        track_flow_.Clear();
        return pose;
      }
      std::vector<BAKeyframe> kfs = {{&kf_pose, depth.data(), nullptr, true, true},
                                     {&pose, dummy.data(), nullptr, false, true}};
      std::vector<BAEdge> edges = {{0, 1, m.target.data(), m.weight.data()}};
      DenseBAOptions ba = opt_.frontend_ba;
      ba.iterations = opt_.tracking_iterations;
      ba.parallel = false;
      RunDenseBA(grid_, kfs, edges, ba);
    }
    double sum = 0, wsum = 0;
    for (int v = 0, p = 0; v < grid_.height; ++v)
      for (int u = 0; u < grid_.width; ++u, ++p) {
        const double w = m.weight[p].sum();
        if (w <= 0) continue;
        sum += w * (m.target[p] - Eigen::Vector2f(u, v)).norm();
        wsum += w;
      }
    *flow_px = wsum > 0 ? sum / wsum : 0.0;
    return pose;
  }

  Keyframe* AddKeyframe(const SlamFrame& frame, CorrespondenceFrame corr, int index,
                        const SE3& pose) {
    auto kf = std::make_unique<Keyframe>();
    kf->id = next_id_++;
    kf->t_ns = frame.t_ns;
    kf->frame_index = index;
    kf->segment = segment_;
    kf->image = frame.image.clone();
    kf->valid = frame.valid.empty() ? cv::Mat() : frame.valid.clone();
    kf->valid_cells = CellsWithValidPixels(kf->valid, grid_);
    kf->corr = std::move(corr);
    kf->world_from_cam = pose;
    const int n = grid_.size();
    const cv::Mat depth_mm =
        frame.depth_mm.empty() && frame.depth_source ? frame.depth_source() : frame.depth_mm;
    if (opt_.photometric_weight > 0) {
      CorrespondenceOptions photo = opt_.correspondence;
      if (depth_mm.empty()) photo.dark_level = opt_.photometric_dark_level_rgb;
      kf->photo = MakePhotometricImage(kf->corr, grid_, photo, opt_.photometric_min_gradient2,
                                       opt_.photometric_step);
    }
    if (!depth_mm.empty()) {
      PERSEUS_CHECK(depth_mm.type() == CV_32F && depth_mm.size() == frame.image.size(),
                    "slam: depth prior must be CV_32F of the image size");
      kf->prior = GridPrior(depth_mm);
    }
    // Initial inverse depth: the prior where there is one, else the segment's typical value.
    double init = 1.0;
    if (SegmentKeyframes() > 0) init = MedianOf(keyframes_.back()->inv_depth);
    kf->inv_depth.assign(n, static_cast<float>(init));
    if (SegmentKeyframes() > 0) SplatDepth(*keyframes_.back(), pose, &kf->inv_depth);
    if (!kf->prior.empty()) {
      std::vector<float> valid;
      for (float p : kf->prior)
        if (p > 0) valid.push_back(p);
      const float fill = valid.empty() ? static_cast<float>(init) : MedianOf(valid);
      // Where the prior has a hole in the valid image, the previous keyframe's depth carried
      // over (when there is one) is a better start than the prior's median.
      const bool carried = SegmentKeyframes() > 0 && !valid.empty();
      for (int p = 0; p < n; ++p) {
        const bool in_image = kf->valid_cells.empty() || kf->valid_cells.ptr<uchar>()[p] > 0;
        if (kf->prior[p] > 0)
          kf->inv_depth[p] = kf->prior[p];
        else if (!(carried && in_image))
          kf->inv_depth[p] = fill;
      }
    }
    keyframes_.push_back(std::move(kf));
    return keyframes_.back().get();
  }

  // Initial inverse depth of a new keyframe at `pose`: the previous keyframe's grid points
  // projected into it (nearest cell, closest point wins), holes filled with the median.
  void SplatDepth(const Keyframe& prev, const SE3& pose, std::vector<float>* out) const {
    const int n = grid_.size();
    std::vector<float> splat(n, 0.0f);
    ProjectionJacobians pj;
    for (int v = 0, p = 0; v < grid_.height; ++v)
      for (int u = 0; u < grid_.width; ++u, ++p) {
        if (!ProjectGridPixel(grid_, prev.world_from_cam, pose, u, v, prev.inv_depth[p], 0.25, &pj))
          continue;
        const int x = static_cast<int>(std::lround(pj.pi.x()));
        const int y = static_cast<int>(std::lround(pj.pi.y()));
        if (x < 0 || y < 0 || x >= grid_.width || y >= grid_.height) continue;
        const float r = static_cast<float>(prev.inv_depth[p] / pj.z);
        float& dst = splat[y * grid_.width + x];
        dst = std::max(dst, r);
      }
    std::vector<float> valid;
    for (float r : splat)
      if (r > 0) valid.push_back(r);
    if (valid.size() < static_cast<size_t>(n / 4)) return;
    const float fill = static_cast<float>(MedianOf(valid));
    for (float& r : splat)
      if (r <= 0) r = fill;
    cv::Mat m(grid_.height, grid_.width, CV_32F, splat.data()), smooth;
    cv::medianBlur(m, smooth, 3);
    out->assign(smooth.ptr<float>(), smooth.ptr<float>() + n);
  }

  // Inverse depth prior on the grid at the normalised scale: 1/depth averaged over each cell's
  // valid pixels; the scale is set from the first prior (median depth → 1).
  std::vector<float> GridPrior(const cv::Mat& depth_mm) {
    const int s = opt_.stride;
    if (!metric_) {
      std::vector<float> d;
      for (int y = 0; y < depth_mm.rows; y += 4)
        for (int x = 0; x < depth_mm.cols; x += 4) {
          const float v = depth_mm.at<float>(y, x);
          if (v > 0 && std::isfinite(v)) d.push_back(v);
        }
      if (d.size() < 16) return {};
      scale_ = MedianOf(d);
      metric_ = true;
    }
    std::vector<float> prior(grid_.size(), 0.0f);
    for (int v = 0, p = 0; v < grid_.height; ++v)
      for (int u = 0; u < grid_.width; ++u, ++p) {
        double sum = 0;
        int n = 0;
        for (int y = v * s; y < (v + 1) * s; ++y)
          for (int x = u * s; x < (u + 1) * s; ++x) {
            const float d = depth_mm.at<float>(y, x);
            if (d > 0 && std::isfinite(d)) {
              sum += scale_ / d;
              ++n;
            }
          }
        if (2 * n >= s * s) prior[p] = static_cast<float>(sum / n);
      }
    return prior;
  }

  Keyframe* Find(int64_t id) const {
    for (const auto& kf : keyframes_)
      if (kf->id == id) return kf.get();
    return nullptr;
  }

  bool HasEdge(int64_t i, int64_t j) const {
    for (const Edge& e : edges_)
      if (e.i == i && e.j == j) return true;
    return false;
  }

  void AddEdgePair(int64_t a, int64_t b) {
    if (!HasEdge(a, b)) edges_.push_back({a, b, {}, 0, false});
    if (!HasEdge(b, a)) edges_.push_back({b, a, {}, 0, false});
  }

  // The keyframes of the current segment, oldest first.
  std::vector<Keyframe*> Segment(int segment) const {
    std::vector<Keyframe*> out;
    for (const auto& kf : keyframes_)
      if (kf->segment == segment) out.push_back(kf.get());
    return out;
  }

  // Returns the best confident fraction of the new keyframe's edges.
  double NewKeyframe(const SlamFrame& frame, CorrespondenceFrame corr, int index,
                     const SE3& guess) {
    Keyframe* kf = AddKeyframe(frame, std::move(corr), index, guess);
    std::vector<Keyframe*> seg = Segment(segment_);
    const int k = static_cast<int>(seg.size()) - 1;
    const bool warm = k + 1 <= opt_.warmup_keyframes;
    const int radius = warm ? opt_.warmup_edge_radius : opt_.forced_neighbours;
    for (int d = 1; d <= radius && k - d >= 0; ++d) AddEdgePair(seg[k - d]->id, kf->id);
    if (!warm) AddProximityEdges(seg, k);

    // First update; its correspondences decide whether the keyframe is trusted at all (before
    // any BA step could move the map).
    const double best = Update(seg, /*reestimate_all=*/false, kf->id);
    if (best < opt_.min_confident_fraction) {
      RemoveKeyframe(kf->id);
      return best;
    }
    for (int u = 1; u < opt_.updates_per_keyframe; ++u) Update(seg, false);
    if (k + 1 == opt_.warmup_keyframes) {
      for (int u = 0; u < opt_.warmup_updates; ++u) Update(seg, u < 2);
      if (!metric_) NormaliseScale(seg);
    }
    MaybeRemoveRedundant(seg);
    return best;
  }

  void AddProximityEdges(const std::vector<Keyframe*>& seg, int k) {
    const int lo = std::max(0, k - opt_.window);
    std::vector<std::pair<double, int>> cand;
    for (int i = lo; i < k - opt_.forced_neighbours; ++i) {
      const double d = 0.5 * (FrameDistance(grid_, seg[k]->world_from_cam, seg[i]->world_from_cam,
                                            seg[k]->inv_depth.data(), opt_.frame_distance_beta) +
                              FrameDistance(grid_, seg[i]->world_from_cam, seg[k]->world_from_cam,
                                            seg[i]->inv_depth.data(), opt_.frame_distance_beta));
      if (d <= opt_.proximity_distance) cand.emplace_back(d, i);
    }
    std::sort(cand.begin(), cand.end());
    std::vector<int> chosen;
    for (const auto& [d, i] : cand) {
      if (static_cast<int>(chosen.size()) >= opt_.max_new_edge_pairs) break;
      bool suppressed = false;
      for (int c : chosen) suppressed |= std::abs(c - i) <= opt_.suppression_radius;
      if (suppressed) continue;
      chosen.push_back(i);
      AddEdgePair(seg[i]->id, seg[k]->id);
    }
  }

  // One update: new correspondences for the young edges of the window, then BA on the window.
  // With check_id ≥ 0, returns the best confident fraction of that keyframe's edges and skips
  // the BA when it is below the threshold.
  double Update(const std::vector<Keyframe*>& seg_all, bool reestimate_all, int64_t check_id = -1) {
    std::vector<Keyframe*> seg;
    for (Keyframe* kf : seg_all)
      if (Find(kf->id) != nullptr) seg.push_back(kf);
    const int n = static_cast<int>(seg.size());
    const int lo = std::max(0, n - opt_.window);
    std::map<int64_t, int> slot;
    for (int k = lo; k < n; ++k) slot[seg[k]->id] = k - lo;
    std::vector<Edge*> active, to_measure;
    for (Edge& e : edges_) {
      if (!slot.count(e.i) || !slot.count(e.j)) continue;
      // Edges from the newest keyframe start from its rough initial depth and are re-measured
      // while young; the others were predicted from a settled depth and are measured once.
      const bool young_from_newest = e.i == seg.back()->id && e.age < opt_.reestimate_updates;
      if (!e.measured || reestimate_all || young_from_newest) to_measure.push_back(&e);
      ++e.age;
      active.push_back(&e);
    }
    ForEachWithEstimator(static_cast<int>(to_measure.size()), opt_.frontend_threads,
                         /*backend=*/false,
                         [&](int k, CorrespondenceEstimator* est) { Measure(to_measure[k], est); });
    double best = 1.0;
    if (check_id >= 0) {
      best = 0;
      for (const Edge* e : active)
        if (e->i == check_id || e->j == check_id) best = std::max(best, e->m.confident_fraction);
      if (best < opt_.min_confident_fraction) return best;
    }
    const int num_fixed = lo == 0 ? 1 : 2;
    RunBA(seg, lo, n, active, slot, num_fixed, opt_.frontend_ba, opt_.ba_iterations);
    return best;
  }

  void Measure(Edge* e, CorrespondenceEstimator* estimator) const {
    const Keyframe* a = Find(e->i);
    const Keyframe* b = Find(e->j);
    e->m = estimator->Estimate(a->corr, b->corr, a->world_from_cam, b->world_from_cam,
                               a->inv_depth.data());
    e->measured = true;
  }

  // Runs work(k, estimator) for every k in [0, n) on up to `threads` threads, each with its own
  // flow estimator (one is not thread-safe): the frontend's (backend false) or the backend's. The
  // items must be independent; an estimator keeps nothing from one edge to the next, so the
  // split does not change any result.
  template <class Work>
  void ForEachWithEstimator(int n, int threads_wanted, bool backend, Work&& work) {
    if (n <= 0) return;
    const int threads = std::clamp(threads_wanted, 1, n);
    // The estimators: the frontend's and helpers, or with backend_light_falloff_gamma the
    // backend's own.
    std::vector<CorrespondenceEstimator*> estimators;
    if (backend && opt_.backend_light_falloff_gamma > 0) {
      CorrespondenceOptions o = opt_.correspondence;
      o.light_falloff_gamma = opt_.backend_light_falloff_gamma;
      while (static_cast<int>(backend_.size()) < threads)
        backend_.push_back(CreateFlowCorrespondence(grid_, o));
      for (int t = 0; t < threads; ++t) estimators.push_back(backend_[t].get());
    } else {
      while (static_cast<int>(helpers_.size()) < threads - 1)
        helpers_.push_back(CreateFlowCorrespondence(grid_, opt_.correspondence));
      estimators.push_back(estimator_.get());
      for (int t = 1; t < threads; ++t) estimators.push_back(helpers_[t - 1].get());
    }
    std::atomic<int> next{0};
    std::mutex mutex;
    std::exception_ptr error;
    auto loop = [&](CorrespondenceEstimator* estimator) {
      try {
        for (int k = next++; k < n; k = next++) work(k, estimator);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        next = n;
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(loop, estimators[t]);
    loop(estimators[0]);
    for (std::thread& t : pool) t.join();
    if (error) std::rethrow_exception(error);
  }

  void RunBA(const std::vector<Keyframe*>& seg, int lo, int hi, const std::vector<Edge*>& active,
             const std::map<int64_t, int>& slot, int num_fixed, DenseBAOptions ba, int iterations,
             bool backend = false) {
    std::vector<BAKeyframe> kfs;
    // The priors BA sees: each keyframe's rescaled (prior_scale_freedom), then fused with its
    // neighbours' (prior_fusion_neighbours), from the whole segment so that the window's first
    // keyframes have neighbours on both sides too.
    const int r = backend || opt_.prior_fusion_in_frontend ? opt_.prior_fusion_neighbours : 0;
    const int n = static_cast<int>(seg.size());
    const int plo = std::max(0, lo - r), phi = std::min(n, hi + r);
    std::vector<std::vector<float>> rescaled(phi - plo);
    std::vector<const std::vector<float>*> prior(phi - plo, nullptr);  // null: none
    for (int k = plo; k < phi; ++k) {
      if (seg[k]->prior.empty()) continue;
      prior[k - plo] = &seg[k]->prior;
      if (opt_.prior_scale_freedom > 0) {
        rescaled[k - plo] = RescaledPrior(*seg[k]);
        prior[k - plo] = &rescaled[k - plo];
      }
    }
    std::vector<std::vector<float>> fused(hi - lo);
    if (r > 0) {
      for (int k = lo; k < hi; ++k) {
        if (prior[k - plo] == nullptr) continue;
        std::vector<std::pair<const Keyframe*, const std::vector<float>*>> others;
        for (int m = std::max(plo, k - r); m < std::min(phi, k + r + 1); ++m)
          if (m != k && prior[m - plo] != nullptr) others.emplace_back(seg[m], prior[m - plo]);
        fused[k - lo] = FusedPrior(*seg[k], *prior[k - plo], others,
                                   backend ? &seg[k]->prior_support : nullptr);
      }
    }
    for (int k = lo; k < hi; ++k) {
      BAKeyframe b;
      b.world_from_cam = &seg[k]->world_from_cam;
      b.inv_depth = seg[k]->inv_depth.data();
      if (!fused[k - lo].empty()) {
        b.inv_depth_prior = fused[k - lo].data();
      } else if (prior[k - plo] != nullptr) {
        b.inv_depth_prior = prior[k - plo]->data();
      }
      b.fixed = k - lo < num_fixed;
      if (seg[k]->position_weight > 0) {
        b.position_prior = &seg[k]->position_prior;
        b.position_weight = seg[k]->position_weight;
      }
      kfs.push_back(b);
    }
    bool with_priors = false;  // RGB-D
    for (int k = lo; k < hi; ++k) with_priors |= prior[k - plo] != nullptr;
    const bool in_frontend =
        with_priors ? opt_.photometric_in_frontend : opt_.photometric_in_frontend_rgb;
    const bool photo = opt_.photometric_weight > 0 && (backend || in_frontend);
    std::vector<BAEdge> edges;
    for (const Edge* e : active) {
      if (!e->measured) continue;
      BAEdge b{slot.at(e->i), slot.at(e->j), e->m.target.data(), e->m.weight.data()};
      if (photo) {
        b.photo_i = &seg[lo + b.i]->photo;
        b.photo_j = &seg[lo + b.j]->photo;
      }
      edges.push_back(b);
    }
    if (edges.empty()) return;
    ba.iterations = iterations;
    ba.prior_weight = opt_.prior_weight;
    ba.prior_relative_exponent = opt_.prior_relative_exponent;
    ba.photometric_weight = opt_.photometric_weight;
    RunDenseBA(grid_, kfs, edges, ba);
  }

  // The keyframe's prior times c = 1 + f (r − 1), r = Σ ρ ρ̂ / Σ ρ̂² over the cells with a prior
  // (SlamOptions::prior_scale_freedom).
  std::vector<float> RescaledPrior(const Keyframe& kf) const {
    double num = 0, den = 0;
    for (size_t p = 0; p < kf.prior.size(); ++p)
      if (kf.prior[p] > 0) {
        num += double(kf.inv_depth[p]) * kf.prior[p];
        den += double(kf.prior[p]) * kf.prior[p];
      }
    const double r = den > 0 ? num / den : 1.0;
    const float c = static_cast<float>(1.0 + opt_.prior_scale_freedom * (r - 1.0));
    std::vector<float> out(kf.prior);
    for (float& v : out)
      if (v > 0) v *= c;
    return out;
  }

  // The prior of `kf` fused with its neighbours' (SlamOptions::prior_fusion_neighbours): for
  // each cell, each neighbour's prior says where kf's ray meets the surface (the point whose
  // inverse depth in the neighbour is the neighbour's prior where it projects). The fused prior is
  // kf's current inverse depth times the mean in log of the ratios those inverse depths have to
  // it, kf's own prior's included, without those more than 0.1 from their median. A neighbour
  // whose estimate does not see kf's point there (occlusion: more than 10% off) has no say.
  std::vector<float> FusedPrior(
      const Keyframe& kf, const std::vector<float>& own,
      const std::vector<std::pair<const Keyframe*, const std::vector<float>*>>& others,
      std::vector<float>* support) const {
    const bool fill_holes = opt_.prior_fusion_fills_holes;
    constexpr double kOutlier = 0.1, kSamePoint = 0.1;
    constexpr double kAgree = 0.02;  // support: within 2% of the fused inverse depth
    const int w = grid_.width, h = grid_.height;
    auto bilinear = [w, h](const std::vector<float>& img, double x, double y, float* out) {
      const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
      if (x0 < 0 || y0 < 0 || x0 + 1 >= w || y0 + 1 >= h) return false;
      const double ax = x - x0, ay = y - y0;
      const float a = img[y0 * w + x0], b = img[y0 * w + x0 + 1], c = img[(y0 + 1) * w + x0],
                  d = img[(y0 + 1) * w + x0 + 1];
      if (!(a > 0 && b > 0 && c > 0 && d > 0)) return false;
      *out = static_cast<float>((1 - ay) * ((1 - ax) * a + ax * b) + ay * ((1 - ax) * c + ax * d));
      return true;
    };
    // Per cell: the log ratios of the priors (kf's own first), at most 1 + others.size().
    const int n = grid_.size();
    const int stride = 1 + static_cast<int>(others.size());
    std::vector<double> logs(static_cast<size_t>(n) * stride);
    std::vector<int> count(n, 0);
    std::vector<uint8_t> has_own(n, 0);
    // Holes are filled only where the image is valid (a cell with a valid pixel), where the
    // prior could have been measured; a model's prior has none there.
    auto fillable = [&](int p) {
      return fill_holes && kf.inv_depth[p] > 0 &&
             (kf.valid_cells.empty() || kf.valid_cells.ptr<uchar>()[p] > 0);
    };
    for (int p = 0; p < n; ++p)
      if (own[p] > 0 && kf.inv_depth[p] > 0) {
        logs[p * stride + count[p]++] = std::log(own[p] / kf.inv_depth[p]);
        has_own[p] = 1;
      }
    for (const auto& [m, prior_m] : others) {
      const SE3 m_from_kf = m->world_from_cam.Inverse() * kf.world_from_cam;
      const Mat3 rot = m_from_kf.rotation_matrix();
      const Vec3 t = m_from_kf.translation();
      for (int v = 0, p = 0; v < h; ++v)
        for (int u = 0; u < w; ++u, ++p) {
          if (!has_own[p] && !fillable(p)) continue;
          // kf's point at inverse depth r seen from m, times r: R (x, y, 1) + r t.
          const double rho = kf.inv_depth[p];
          const Vec3 ray = rot * Vec3((u - grid_.cx) / grid_.fx, (v - grid_.cy) / grid_.fy, 1.0);
          auto project = [&](double r, double* x, double* y) {
            const Vec3 q = ray + r * t;
            if (q.z() < 0.25) return false;
            *x = grid_.fx * q.x() / q.z() + grid_.cx;
            *y = grid_.fy * q.y() / q.z() + grid_.cy;
            return true;
          };
          double x = 0, y = 0;
          float est_m = 0, prior_at = 0;
          if (!project(rho, &x, &y) || !bilinear(m->inv_depth, x, y, &est_m)) continue;
          const double expected = rho / (ray.z() + rho * t.z());  // kf's point seen from m
          if (std::abs(est_m - expected) > kSamePoint * expected) continue;
          // Where kf's ray meets the surface m's prior describes: the r whose point has m's
          // prior as its inverse depth in m, 1 / (ray_z / r + t_z) = prior (two fixed-point steps,
          // the prior sampled again where that point projects).
          double r = rho;
          bool ok = true;
          for (int it = 0; it < 2 && ok; ++it) {
            ok = project(r, &x, &y) && bilinear(*prior_m, x, y, &prior_at);
            const double den = 1.0 / prior_at - t.z();
            ok = ok && den > 0 && ray.z() > 0;
            if (ok) r = ray.z() / den;
          }
          if (!ok || !(r > 0)) continue;
          logs[p * stride + count[p]++] = std::log(r / rho);
        }
    }
    if (support != nullptr) support->assign(n, 0.0f);
    std::vector<float> out(own);
    std::vector<double> sorted;
    for (int p = 0; p < n; ++p) {
      // A cell without a prior of its own takes the neighbours' where two or more see it.
      if (count[p] == 0 || (!has_own[p] && count[p] < 2)) continue;
      double* l = &logs[p * stride];
      sorted.assign(l, l + count[p]);
      std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
      const double med = sorted[sorted.size() / 2];
      double sum = 0;
      int cnt = 0;
      for (int k = 0; k < count[p]; ++k)
        if (std::abs(l[k] - med) <= kOutlier) sum += l[k], ++cnt;
      const double fused = sum / cnt;
      out[p] = static_cast<float>(kf.inv_depth[p] * std::exp(fused));
      const int first = has_own[p];  // the neighbours' entries
      if (support != nullptr && count[p] > first) {
        int agree = 0;
        for (int k = first; k < count[p]; ++k) agree += std::abs(l[k] - fused) <= kAgree;
        (*support)[p] = static_cast<float>(agree) / static_cast<float>(count[p] - first);
      }
    }
    return out;
  }

  // Monocular: mean inverse depth 1 (DROID normalises before its global BA).
  void NormaliseScale(const std::vector<Keyframe*>& seg) {
    double sum = 0;
    int n = 0;
    for (const Keyframe* kf : seg)
      for (float r : kf->inv_depth) sum += r, ++n;
    if (n == 0 || sum <= 0) return;
    const double s = sum / n;  // new inverse depth = old / s; translations × s
    const SE3 origin = seg.front()->world_from_cam;
    for (Keyframe* kf : seg) {
      for (float& r : kf->inv_depth) r = static_cast<float>(r / s);
      const SE3 rel = origin.Inverse() * kf->world_from_cam;
      kf->world_from_cam = origin * SE3(rel.rotation(), rel.translation() * s);
    }
  }

  void MaybeRemoveRedundant(const std::vector<Keyframe*>& seg_all) {
    std::vector<Keyframe*> seg;
    for (Keyframe* kf : seg_all)
      if (Find(kf->id) != nullptr) seg.push_back(kf);
    const int n = static_cast<int>(seg.size());
    if (n < opt_.warmup_keyframes + 1) return;
    Keyframe* a = seg[n - 3];
    Keyframe* b = seg[n - 2];
    Keyframe* c = seg[n - 1];
    const double dab = FrameDistance(grid_, a->world_from_cam, b->world_from_cam,
                                     a->inv_depth.data(), opt_.frame_distance_beta);
    const double dbc = FrameDistance(grid_, b->world_from_cam, c->world_from_cam,
                                     b->inv_depth.data(), opt_.frame_distance_beta);
    if (dab < opt_.keyframe_removal_distance && dbc < opt_.keyframe_removal_distance) {
      FrameRecord rec;
      rec.t_ns = b->t_ns;
      rec.index = b->frame_index;
      rec.segment = b->segment;
      rec.gray = b->corr.gray;
      frames_.push_back(std::move(rec));
      RemoveKeyframe(b->id);
      AddEdgePair(a->id, c->id);
    }
  }

  void RemoveKeyframe(int64_t id) {
    edges_.erase(std::remove_if(edges_.begin(), edges_.end(),
                                [&](const Edge& e) { return e.i == id || e.j == id; }),
                 edges_.end());
    keyframes_.erase(std::remove_if(keyframes_.begin(), keyframes_.end(),
                                    [&](const auto& kf) { return kf->id == id; }),
                     keyframes_.end());
  }

  // ---- Backend ------------------------------------------------------------------------------

  // Counts the steps of the work after the stream and reports each one done (and none, first).
  struct Steps {
    Steps(const Slam::StepProgress& p, int n) : progress(p), total(n) {
      if (progress) progress(0, total);
    }
    const Slam::StepProgress& progress;
    int total = 0;
    int done = 0;
    void Done() {
      ++done;
      if (progress) progress(done, total);
    }
  };

  // GlobalBA's steps: per segment of three or more keyframes, the first solve and each round's
  // correspondences and BA.
  int GlobalBASteps(int rounds, bool solve_first) const {
    int steps = 0;
    for (int s = 0; s <= segment_; ++s) {
      if (Segment(s).size() >= 3) steps += (solve_first ? 1 : 0) + 2 * rounds;
    }
    return steps;
  }

  // `rounds` of correspondence refinement + BA over every segment; with solve_first, a BA on the
  // correspondences measured last comes before them (when only the BA's terms have changed).
  void GlobalBA(int rounds, bool solve_first, Steps* steps) {
    for (int s = 0; s <= segment_; ++s) {
      std::vector<Keyframe*> seg = Segment(s);
      const int n = static_cast<int>(seg.size());
      if (n < 3) continue;
      // Proximity edges over the whole segment.
      std::vector<std::tuple<double, int, int>> cand;
      for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) {
          const double d = FrameDistance(grid_, seg[i]->world_from_cam, seg[j]->world_from_cam,
                                         seg[i]->inv_depth.data(), opt_.frame_distance_beta);
          if (d <= opt_.backend_proximity_distance) cand.emplace_back(d, i, j);
        }
      std::sort(cand.begin(), cand.end());
      std::vector<std::pair<int, int>> chosen;
      int pairs = 0;
      for (const Edge& e : edges_) pairs += Find(e.i) && Find(e.i)->segment == s;
      pairs /= 2;
      for (const auto& [d, i, j] : cand) {
        if (pairs >= opt_.backend_edges_per_keyframe * n / 2) break;
        if (HasEdge(seg[i]->id, seg[j]->id)) continue;
        bool suppressed = false;
        for (const auto& [a, b] : chosen)
          suppressed |= std::abs(a - i) <= opt_.backend_suppression_radius &&
                        std::abs(b - j) <= opt_.backend_suppression_radius;
        if (suppressed) continue;
        chosen.emplace_back(i, j);
        AddEdgePair(seg[i]->id, seg[j]->id);
        ++pairs;
      }
      PERSEUS_LOG_DEBUG("slam: global BA of segment {}: {} keyframes, {} edge pairs ({} added)", s,
                        n, pairs, chosen.size());
      std::map<int64_t, int> slot;
      for (int k = 0; k < n; ++k) slot[seg[k]->id] = k;
      std::vector<Edge*> active;  // the segment's edges (RunBA skips unmeasured ones)
      for (Edge& e : edges_)
        if (slot.count(e.i) && slot.count(e.j)) active.push_back(&e);
      if (solve_first) {
        RunBA(seg, 0, n, active, slot, 1, opt_.backend_ba, opt_.backend_ba_iterations, true);
        steps->Done();
      }
      for (int round = 0; round < rounds; ++round) {
        ForEachWithEstimator(static_cast<int>(active.size()), opt_.finish_threads, /*backend=*/true,
                             [&](int k, CorrespondenceEstimator* est) { Measure(active[k], est); });
        steps->Done();
        RunBA(seg, 0, n, active, slot, 1, opt_.backend_ba, opt_.backend_ba_iterations, true);
        steps->Done();
      }
    }
  }

  // ---- Trajectory filler --------------------------------------------------------------------

  void FillTrajectory() {
    std::vector<StampedPose> poses;
    for (const auto& kf : keyframes_) poses.push_back({kf->t_ns, kf->world_from_cam});
    // Every frame is independent: refined in parallel, each into its own slot.
    std::vector<std::optional<StampedPose>> filled(frames_.size());
    ForEachWithEstimator(
        static_cast<int>(frames_.size()), opt_.finish_threads, /*backend=*/true,
        [&](int k, CorrespondenceEstimator* est) { filled[k] = FillFrame(frames_[k], est); });
    for (const auto& p : filled)
      if (p) poses.push_back(*p);
    std::sort(poses.begin(), poses.end(),
              [](const StampedPose& a, const StampedPose& b) { return a.t_ns < b.t_ns; });
    trajectory_.clear();
    for (const StampedPose& p : poses)
      if (trajectory_.empty() || p.t_ns > trajectory_.back().t_ns)
        trajectory_.push_back({p.t_ns, Scaled(p.pose)});
  }

  // The pose of one non-keyframe from its neighbouring keyframes (none when it lies outside
  // the map).
  std::optional<StampedPose> FillFrame(const FrameRecord& f,
                                       CorrespondenceEstimator* estimator) const {
    // Neighbouring keyframes of the same segment in time.
    const Keyframe* before = nullptr;
    const Keyframe* after = nullptr;
    for (const auto& kf : keyframes_) {
      if (kf->segment != f.segment) continue;
      if (kf->t_ns <= f.t_ns && (!before || kf->t_ns > before->t_ns)) before = kf.get();
      if (kf->t_ns >= f.t_ns && (!after || kf->t_ns < after->t_ns)) after = kf.get();
    }
    if (!before && !after) return std::nullopt;
    if (!before) before = after;
    if (!after) after = before;
    if (f.lost && (before == after)) return std::nullopt;  // a lost frame outside the map
    const double s = after->t_ns == before->t_ns
                         ? 0.0
                         : double(f.t_ns - before->t_ns) / double(after->t_ns - before->t_ns);
    SE3 pose = Interpolate(before->world_from_cam, after->world_from_cam, s);
    if (const Keyframe* ref = f.ref_id >= 0 ? Find(f.ref_id) : nullptr)
      pose = ref->world_from_cam * f.ref_from_cam;
    if (opt_.refine_non_keyframes && !f.lost && !f.gray.empty())
      pose = RefineFramePose(f, pose, before, after, estimator);
    return StampedPose{f.t_ns, pose};
  }

  SE3 RefineFramePose(const FrameRecord& f, const SE3& guess, const Keyframe* a, const Keyframe* b,
                      CorrespondenceEstimator* estimator) const {
    const CorrespondenceFrame fc =
        MakeCorrespondenceFrame(f.gray, cv::Mat(), grid_, opt_.correspondence);
    SE3 pa = a->world_from_cam, pb = b->world_from_cam, pf = guess;
    std::vector<float> da = a->inv_depth, db = b->inv_depth, df(grid_.size(), 1.0f);
    std::vector<EdgeMeasurement> ms;
    ms.push_back(estimator->Estimate(a->corr, fc, pa, pf, da.data()));
    if (b != a) ms.push_back(estimator->Estimate(b->corr, fc, pb, pf, db.data()));
    std::vector<BAKeyframe> kfs = {{&pa, da.data(), nullptr, true, true},
                                   {&pb, db.data(), nullptr, true, true},
                                   {&pf, df.data(), nullptr, false, true}};
    std::vector<BAEdge> edges;
    edges.push_back({0, 2, ms[0].target.data(), ms[0].weight.data()});
    if (ms.size() > 1) edges.push_back({1, 2, ms[1].target.data(), ms[1].weight.data()});
    double best = 0;
    for (const auto& m : ms) best = std::max(best, m.confident_fraction);
    if (best < opt_.min_confident_fraction) return guess;
    DenseBAOptions ba = opt_.backend_ba;
    ba.iterations = opt_.non_keyframe_iterations;
    ba.parallel = false;
    RunDenseBA(grid_, kfs, edges, ba);
    return pf;
  }

  SlamOptions opt_;
  int input_w_, input_h_;
  GridCamera grid_;
  std::unique_ptr<CorrespondenceEstimator> estimator_;
  // Frame tracking has its own estimator, warm-started from frame to frame; the edges' searches
  // start from zero.
  std::unique_ptr<CorrespondenceEstimator> tracker_;
  ResidualFlow track_flow_;  // the last tracking search's flows, against this keyframe
  int64_t track_flow_keyframe_ = -1;
  std::vector<std::unique_ptr<CorrespondenceEstimator>> helpers_;  // estimator_'s, more threads
  // With backend_light_falloff_gamma: the estimators of the work at Finish(), one per thread.
  std::vector<std::unique_ptr<CorrespondenceEstimator>> backend_;
  SE3 last_pose_, prev_pose_;
  bool have_last_ = false, have_velocity_ = false;
  std::vector<std::unique_ptr<Keyframe>> keyframes_;
  std::vector<Edge> edges_;
  std::vector<FrameRecord> frames_;
  std::vector<FrameResult> results_;
  std::vector<StampedPose> trajectory_;
  SlamTiming timing_;
  int64_t next_id_ = 0;
  int segment_ = 0;
  int restarts_ = 0;
  int lost_in_row_ = 0;
  double scale_ = 1.0;
  bool metric_ = false;
  bool finished_ = false;
  std::unique_ptr<BoundedQueue<SlamFrame>> queue_;
  std::thread worker_;
};

Slam::Slam(const PinholeCamera& camera, const SlamOptions& options)
    : impl_(std::make_unique<Impl>(camera, options)) {}
Slam::~Slam() = default;
void Slam::Track(SlamFrame frame) { impl_->Track(std::move(frame)); }
void Slam::Finish(const StepProgress& progress) { impl_->Finish(progress); }
void Slam::RefineWithPositions(const std::vector<KnownPosition>& positions,
                               const PositionRefinementOptions& options,
                               const StepProgress& progress) {
  impl_->RefineWithPositions(positions, options, progress);
}
Trajectory Slam::trajectory() const { return impl_->trajectory(); }
std::vector<KeyframeResult> Slam::keyframes() const { return impl_->keyframes(); }
const std::vector<FrameResult>& Slam::frame_results() const { return impl_->frame_results(); }
const SlamTiming& Slam::timing() const { return impl_->timing(); }
double Slam::scale_mm() const { return impl_->scale_mm(); }
bool Slam::metric() const { return impl_->metric(); }
int Slam::num_restarts() const { return impl_->num_restarts(); }
const GridCamera& Slam::grid() const { return impl_->grid(); }

}  // namespace perseus::slam

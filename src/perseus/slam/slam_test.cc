#include "perseus/slam/slam.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "perseus/geometry/sim3.h"
#include "perseus/geometry/so3.h"
#include "perseus/geometry/umeyama.h"
#include "perseus/slam/synthetic_scene.h"
#include "perseus/util/check.h"
#include "perseus/util/statistics.h"
#include "perseus/util/testing.h"

namespace perseus::slam {
namespace {

struct Sequence {
  PinholeCamera camera{192, 192, 110, 110, 95.5, 95.5};
  std::vector<SE3> poses;
  std::vector<cv::Mat> images, depths;
  std::vector<int64_t> t_ns;
};

// The camera advances toward the textured wall and drifts sideways, turning slightly.
Sequence MakeSequence(int frames, Rng& rng, double noise = 1.0) {
  SyntheticSceneOptions so;
  so.noise_sigma = noise;
  SyntheticScene scene(so, rng);
  Sequence s;
  for (int k = 0; k < frames; ++k) {
    const double a = 0.04 * k;
    s.poses.push_back(SE3(so3::Exp(Vec3(0.05 * std::sin(a), 0.1 * std::sin(0.7 * a), 0.05 * a)),
                          Vec3(0.6 * std::sin(a), 0.2 * (1 - std::cos(a)), 0.02 * k)));
    cv::Mat img, depth;
    scene.Render(s.camera, s.poses.back(), &img, &depth, &rng);
    s.images.push_back(img);
    s.depths.push_back(depth);
    s.t_ns.push_back(int64_t(k) * 33333333);
  }
  return s;
}

struct Ate {
  double rmse = 0, path = 0;
  int matched = 0;
};

Ate ComputeAte(const Trajectory& est, const Sequence& s, bool with_scale) {
  std::vector<Vec3> src, dst;
  Ate out;
  for (size_t k = 0; k < s.poses.size(); ++k) {
    const auto p = est.At(s.t_ns[k]);
    if (!p) continue;
    src.push_back(p->translation());
    dst.push_back(s.poses[k].translation());
    if (k > 0) out.path += (s.poses[k].translation() - s.poses[k - 1].translation()).norm();
  }
  out.matched = static_cast<int>(src.size());
  out.rmse = AlignUmeyama(src, dst, with_scale).rmse;
  return out;
}

// Ground truth over estimate for each grid cell of a keyframe, the estimate in mm (the scene
// unit is 10 mm in the RGB-D tests).
std::vector<double> DepthRatios(const KeyframeResult& kf, const Sequence& s) {
  cv::Mat truth;
  cv::resize(s.depths[kf.frame_index], truth, kf.inv_depth.size(), 0, 0, cv::INTER_AREA);
  std::vector<double> ratio;
  for (int y = 0; y < truth.rows; ++y)
    for (int x = 0; x < truth.cols; ++x)
      ratio.push_back(1.0 / (kf.inv_depth.at<float>(y, x) * 10.0 * truth.at<float>(y, x)));
  return ratio;
}

SlamOptions TestOptions() {
  // The 192×192 test input has a 24×24 grid: a lower keyframe threshold than DROID's 2.4 grid px
  // (tuned for 48×48) keeps keyframes as far apart in the image.
  SlamOptions o;
  o.window = 12;
  o.motion_threshold = 1.0;
  return o;
}

TEST(SlamOptions, DefaultsAreValid) { EXPECT_TRUE(SlamOptions().Check()); }

TEST(Slam, TracksASyntheticSequenceInRgbMode) {
  Rng rng = testing::TestRng();
  const Sequence s = MakeSequence(50, rng);
  Slam slam(s.camera, TestOptions());
  for (size_t k = 0; k < s.images.size(); ++k) slam.Track({s.images[k], {}, {}, s.t_ns[k], {}});
  slam.Finish();
  int lost = 0;
  for (const FrameResult& r : slam.frame_results()) {
    lost += r.status == TrackingStatus::kLost;
    if (r.status == TrackingStatus::kLost || r.keyframe)
      std::printf("t %.3f kf %d flow %.2f conf %.2f %s\n", r.t_ns * 1e-9, r.keyframe, r.flow_px,
                  r.confident_fraction, r.reason);
  }
  EXPECT_EQ(lost, 0);
  EXPECT_GE(slam.keyframes().size(), 5u);
  const Ate ate = ComputeAte(slam.trajectory(), s, true);
  EXPECT_EQ(ate.matched, 50);
  std::printf("RGB: %zu keyframes, ATE %.4f over path %.3f (%.2f%%), frontend %.1f ms/frame\n",
              slam.keyframes().size(), ate.rmse, ate.path, 100 * ate.rmse / ate.path,
              1e3 * slam.timing().frontend_s / slam.timing().frames);
  EXPECT_LT(ate.rmse, 0.02 * ate.path);
}

TEST(Slam, DepthPriorGivesMetricScale) {
  Rng rng = testing::TestRng();
  const Sequence s = MakeSequence(40, rng);
  Slam slam(s.camera, TestOptions());
  // Depth in "mm": the scene unit is 10 mm; a 3% scale error on the prior.
  for (size_t k = 0; k < s.images.size(); ++k)
    slam.Track({s.images[k], s.depths[k] * (10.0 * 1.03), {}, s.t_ns[k], {}});
  slam.Finish();
  EXPECT_TRUE(slam.metric());
  std::vector<Vec3> src, dst;
  double path = 0;
  for (size_t k = 0; k < s.poses.size(); ++k) {
    const auto p = slam.trajectory().At(s.t_ns[k]);
    ASSERT_TRUE(p.has_value());
    src.push_back(p->translation());
    dst.push_back(10.0 * s.poses[k].translation());
    if (k > 0) path += 10.0 * (s.poses[k].translation() - s.poses[k - 1].translation()).norm();
  }
  const AlignmentResult sim = AlignUmeyama(src, dst, true);
  const AlignmentResult se3 = AlignUmeyama(src, dst, false);
  std::printf("RGB-D: scale %.4f (prior 1.03), SE3 ATE %.3f mm, Sim3 ATE %.3f mm, path %.1f mm\n",
              1.0 / sim.dst_from_src.scale(), se3.rmse, sim.rmse, path);
  // The map (keyframe depth) follows the prior's scale, 1.03 × true, to within 1%.
  std::vector<double> ratio;
  for (const KeyframeResult& kf : slam.keyframes()) {
    const std::vector<double> r = DepthRatios(kf, s);
    ratio.insert(ratio.end(), r.begin(), r.end());
  }
  const double depth_scale = Median(ratio);
  std::printf("RGB-D: keyframe depth scale %.4f (prior 1.03)\n", depth_scale);
  EXPECT_NEAR(depth_scale, 1.03, 0.01);
  // The trajectory follows it less tightly: on this sequence its path comes out 1.0% long even
  // with an exact prior (1.0027 without the photometric term and the gain normalisation), a bias
  // of the measured motion that the prior does not correct (issue 5's notes).
  EXPECT_NEAR(1.0 / sim.dst_from_src.scale(), 1.03, 0.02);
  EXPECT_LT(sim.rmse, 0.02 * path);
}

// A learned depth model's scale flickers from frame to frame (here 8% per frame). With the prior's
// per-keyframe scale partly free (SlamOptions::prior_scale_freedom) the flow between keyframes
// has a say in their relative scale: the keyframes' scales spread less (0.047 → 0.034 in log on
// this sequence) and the trajectory's shape improves.
TEST(Slam, PerKeyframePriorScaleAbsorbsScaleFlicker) {
  Rng rng = testing::TestRng();
  const Sequence s = MakeSequence(80, rng);
  std::vector<double> flicker;
  for (size_t k = 0; k < s.images.size(); ++k) flicker.push_back(1.0 + 0.08 * rng.Normal(0, 1));
  struct Result {
    double ate = 0, scale = 0, spread = 0;  // Sim3 ATE, median and spread of keyframe scales
  };
  auto run = [&](double freedom) {
    SlamOptions o = TestOptions();
    o.prior_scale_freedom = freedom;
    o.prior_fusion_neighbours = 0;  // the scale freedom alone (fusion averages flicker too)
    Slam slam(s.camera, o);
    for (size_t k = 0; k < s.images.size(); ++k)
      slam.Track({s.images[k], s.depths[k] * (10.0 * flicker[k]), {}, s.t_ns[k], {}});
    slam.Finish();
    std::vector<double> scales;
    for (const KeyframeResult& kf : slam.keyframes()) scales.push_back(Median(DepthRatios(kf, s)));
    Result r;
    r.scale = Median(scales);
    for (double v : scales) r.spread += std::pow(std::log(v / r.scale), 2) / scales.size();
    r.spread = std::sqrt(r.spread);
    r.ate = 10.0 * ComputeAte(slam.trajectory(), s, true).rmse;  // scene units → mm
    return r;
  };
  const Result fixed = run(0.0);
  const Result free = run(0.5);
  std::printf(
      "flickering prior: Sim3 ATE %.4f / %.4f mm, keyframe scale %.4f / %.4f, spread "
      "%.4f / %.4f (as given / freedom 0.5)\n",
      fixed.ate, free.ate, fixed.scale, free.scale, fixed.spread, free.spread);
  EXPECT_LT(free.spread, fixed.spread);
  EXPECT_LT(free.ate, fixed.ate);
}

// A learned depth model's error differs from view to view. Fusing each keyframe's prior with its
// neighbours' (SlamOptions::prior_fusion_neighbours) averages the errors of several views: with
// an independent smooth 6% error field on every frame's prior the keyframes' depth comes out
// closer to the truth than with each keyframe's own prior.
TEST(Slam, FusingNeighbouringPriorsAveragesTheirErrors) {
  Rng rng = testing::TestRng();
  const Sequence s = MakeSequence(60, rng);
  std::vector<cv::Mat> priors;
  for (const cv::Mat& depth : s.depths) {
    cv::Mat coarse(6, 6, CV_32F), field;
    for (int i = 0; i < 36; ++i) coarse.at<float>(i) = static_cast<float>(rng.Normal(0, 0.06));
    cv::resize(coarse, field, depth.size(), 0, 0, cv::INTER_CUBIC);
    priors.push_back(depth.mul(1.0f + field) * 10.0);
  }
  // Keyframe depth error after one scale, Sim3 ATE (mm), mean prior support.
  auto run = [&](int neighbours, bool exact = false) {
    SlamOptions o = TestOptions();
    o.prior_fusion_neighbours = neighbours;
    Slam slam(s.camera, o);
    for (size_t k = 0; k < s.images.size(); ++k)
      slam.Track({s.images[k], exact ? s.depths[k] * 10.0 : priors[k], {}, s.t_ns[k], {}});
    slam.Finish();
    std::vector<double> ratios, error;
    double support = 0;
    int cells = 0;
    for (const KeyframeResult& kf : slam.keyframes()) {
      const std::vector<double> r = DepthRatios(kf, s);
      ratios.insert(ratios.end(), r.begin(), r.end());
      EXPECT_EQ(kf.prior_support.empty(), neighbours == 0);
      for (auto it = kf.prior_support.begin<float>(); it != kf.prior_support.end<float>(); ++it) {
        EXPECT_TRUE(*it >= 0 && *it <= 1) << *it;
        support += *it, ++cells;
      }
    }
    const double scale = Median(ratios);
    for (double r : ratios) error.push_back(std::abs(r / scale - 1.0));
    return std::make_tuple(Median(error), 10.0 * ComputeAte(slam.trajectory(), s, true).rmse,
                           cells > 0 ? support / cells : 0.0);
  };
  const auto [own_error, own_ate, no_support] = run(0);
  const auto [fused_error, fused_ate, support] = run(3);
  const auto [exact_error, exact_ate, exact_support] = run(3, true);
  std::printf("prior support: %.3f with the noisy priors, %.3f with exact ones\n", support,
              exact_support);
  // The noisy priors disagree where the exact ones agree.
  EXPECT_LT(support, 0.8 * exact_support);
  std::printf(
      "noisy priors: keyframe depth error %.4f / %.4f, Sim3 ATE %.4f / %.4f mm (own / fused)\n",
      own_error, fused_error, own_ate, fused_ate);
  EXPECT_LT(fused_error, 0.8 * own_error);
  EXPECT_LT(fused_ate, 1.2 * own_ate);
}

// A depth prior whose scale drifts along the sequence (here 1.0 → 1.2 over 60 frames, as a
// learned model's does where the view changes) drags the map's scale with it; known camera
// positions (a robot's, carried into the SLAM frame by one similarity, as the pipeline does) in a
// second global BA take the scale along the way from them: the keyframes' depth scales spread less
// and the trajectory's shape is closer to the truth.
TEST(Slam, KnownPositionsCorrectAPriorsScaleDrift) {
  Rng rng = testing::TestRng();
  const Sequence s = MakeSequence(60, rng);
  Slam slam(s.camera, TestOptions());
  for (size_t k = 0; k < s.images.size(); ++k) {
    const double drift = 1.0 + 0.2 * static_cast<double>(k) / (s.images.size() - 1);
    slam.Track({s.images[k], s.depths[k] * (10.0 * drift), {}, s.t_ns[k], {}});
  }
  // The work after the stream reports its steps: 0 first, one more each time, all at the end.
  std::vector<std::pair<int, int>> steps;
  auto record = [&](int done, int total) { steps.emplace_back(done, total); };
  slam.Finish(record);
  ASSERT_GE(steps.size(), 3u);  // at least one round's correspondences and BA, and the filler
  for (size_t i = 0; i < steps.size(); ++i) {
    EXPECT_EQ(steps[i].first, static_cast<int>(i));
    EXPECT_EQ(steps[i].second, steps.back().first);
  }
  auto spread = [&]() {
    std::vector<double> scales;
    for (const KeyframeResult& kf : slam.keyframes()) scales.push_back(Median(DepthRatios(kf, s)));
    const double m = Median(scales);
    double v = 0;
    for (double x : scales) v += std::pow(std::log(x / m), 2) / scales.size();
    return std::sqrt(v);
  };
  const double spread_before = spread();
  const double ate_before = 10.0 * ComputeAte(slam.trajectory(), s, true).rmse;
  // The true positions (mm) into the SLAM frame through the similarity of the trajectory.
  std::vector<Vec3> src, dst;
  for (size_t k = 0; k < s.poses.size(); ++k) {
    src.push_back(10.0 * s.poses[k].translation());
    dst.push_back(slam.trajectory().At(s.t_ns[k])->translation());
  }
  const Sim3 slam_from_true = AlignUmeyama(src, dst, true).dst_from_src;
  std::vector<KnownPosition> known;
  for (const KeyframeResult& kf : slam.keyframes()) {
    const Vec3 truth = 10.0 * s.poses[kf.frame_index].translation();
    known.push_back({kf.t_ns, slam_from_true * truth, 0.05 * slam_from_true.scale()});
  }
  steps.clear();
  slam.RefineWithPositions(known, {}, record);
  ASSERT_FALSE(steps.empty());
  EXPECT_EQ(steps.front().first, 0);
  EXPECT_EQ(steps.back().first, steps.back().second);
  const double spread_after = spread();
  const double ate_after = 10.0 * ComputeAte(slam.trajectory(), s, true).rmse;
  std::printf("drifting prior: keyframe scale spread %.4f → %.4f, Sim3 ATE %.4f → %.4f mm\n",
              spread_before, spread_after, ate_before, ate_after);
  EXPECT_GT(slam.timing().refine_s, 0);
  EXPECT_LT(spread_after, 0.5 * spread_before);
  EXPECT_LT(ate_after, ate_before);
  // Bad positions are one clear error.
  known.front().sigma = 0;
  EXPECT_THROW(slam.RefineWithPositions(known), perseus::Error);
}

// A depth source in place of a per-frame prior is asked only for the frames that become
// keyframes, and the result is the same as with the prior given on every frame.
TEST(Slam, DepthSourceRunsOnlyOnKeyframesAndGivesTheSameMap) {
  Rng rng = testing::TestRng();
  const Sequence s = MakeSequence(40, rng);
  Slam eager(s.camera, TestOptions()), lazy(s.camera, TestOptions());
  std::vector<int> asked;
  for (size_t k = 0; k < s.images.size(); ++k) {
    const cv::Mat depth = s.depths[k] * 10.0;
    eager.Track({s.images[k], depth, {}, s.t_ns[k], {}});
    SlamFrame f{s.images[k], {}, {}, s.t_ns[k], {}};
    f.depth_source = [&asked, depth, k] {
      asked.push_back(static_cast<int>(k));
      return depth;
    };
    lazy.Track(std::move(f));
  }
  eager.Finish();
  lazy.Finish();
  ASSERT_TRUE(lazy.metric());
  std::vector<int> keyframe_frames;
  for (const KeyframeResult& kf : lazy.keyframes()) keyframe_frames.push_back(kf.frame_index);
  // Every keyframe was asked once; at most a few more frames (keyframe candidates rejected).
  for (int f : keyframe_frames) EXPECT_EQ(std::count(asked.begin(), asked.end(), f), 1) << f;
  EXPECT_LE(asked.size(), keyframe_frames.size() + 2);
  EXPECT_LT(asked.size(), s.images.size() / 2);
  const auto a = eager.keyframes(), b = lazy.keyframes();
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].frame_index, b[k].frame_index);
    EXPECT_LT((a[k].world_from_cam.translation() - b[k].world_from_cam.translation()).norm(), 1e-9);
    EXPECT_EQ(cv::norm(a[k].inv_depth, b[k].inv_depth, cv::NORM_INF), 0.0);
  }
}

// Without depth priors (RGB) the frontend leaves the photometric term to the global BA
// (photometric_in_frontend_rgb), with them (RGB-D) it uses it (photometric_in_frontend): the
// frontend's keyframe poses then equal, or differ from, those of a run without the term.
TEST(Slam, ThePhotometricTermInTheFrontendFollowsTheMode) {
  Rng rng = testing::TestRng();
  const Sequence s = MakeSequence(30, rng);
  auto keyframe_poses = [&](SlamOptions o, bool rgbd) {
    o.global_ba = false;
    Slam slam(s.camera, o);
    for (size_t k = 0; k < s.images.size(); ++k)
      slam.Track({s.images[k], rgbd ? cv::Mat(s.depths[k] * 10.0) : cv::Mat(), {}, s.t_ns[k], {}});
    slam.Finish();
    std::vector<Vec3> out;
    for (const KeyframeResult& kf : slam.keyframes())
      out.push_back(kf.world_from_cam.translation());
    return out;
  };
  SlamOptions flow_only = TestOptions(), rgb_in_frontend = TestOptions();
  flow_only.photometric_weight = 0;
  rgb_in_frontend.photometric_in_frontend_rgb = true;
  ASSERT_FALSE(TestOptions().photometric_in_frontend_rgb);
  ASSERT_TRUE(TestOptions().photometric_in_frontend);
  EXPECT_EQ(keyframe_poses(TestOptions(), false), keyframe_poses(flow_only, false));
  EXPECT_NE(keyframe_poses(rgb_in_frontend, false), keyframe_poses(flow_only, false));
  const auto rgbd = keyframe_poses(TestOptions(), true);
  EXPECT_NE(rgbd, keyframe_poses(flow_only, true));
  EXPECT_EQ(rgbd, keyframe_poses(rgb_in_frontend, true));
}

// A measured depth prior runs with MeasuredPriorOptions in place of the model's settings: the
// same keyframes as a model prior with those three options set by hand, other ones than a
// model prior with its own.
TEST(Slam, AMeasuredPriorRunsWithItsOwnSettings) {
  SlamOptions measured = TestOptions();
  measured.prior_kind = DepthPriorKind::kMeasured;
  measured.measured_prior.photometric_in_frontend = false;
  measured.measured_prior.dark_level = 20;
  measured.measured_prior.prior_scale_freedom = 0.0;
  ASSERT_TRUE(measured.photometric_in_frontend);
  ASSERT_GT(measured.prior_scale_freedom, 0.0);
  const SlamOptions resolved = measured.ForPriorKind();
  EXPECT_FALSE(resolved.photometric_in_frontend);
  EXPECT_EQ(resolved.correspondence.dark_level, 20);
  EXPECT_EQ(resolved.prior_scale_freedom, 0.0);
  const SlamOptions model = TestOptions().ForPriorKind();  // unchanged
  EXPECT_TRUE(model.photometric_in_frontend);
  EXPECT_EQ(model.correspondence.dark_level, TestOptions().correspondence.dark_level);
  EXPECT_EQ(model.prior_scale_freedom, TestOptions().prior_scale_freedom);
  measured.measured_prior.dark_level = 300;
  EXPECT_FALSE(measured.Check());
  measured.measured_prior.dark_level = 20;

  Rng rng = testing::TestRng();
  const Sequence s = MakeSequence(30, rng);
  auto keyframe_poses = [&](const SlamOptions& o) {
    Slam slam(s.camera, o);
    for (size_t k = 0; k < s.images.size(); ++k)
      slam.Track({s.images[k], cv::Mat(s.depths[k] * 10.0 * 1.03), {}, s.t_ns[k], {}});
    slam.Finish();
    std::vector<Vec3> out;
    for (const KeyframeResult& kf : slam.keyframes())
      out.push_back(kf.world_from_cam.translation());
    return out;
  };
  SlamOptions by_hand = TestOptions();
  by_hand.photometric_in_frontend = false;
  by_hand.correspondence.dark_level = 20;
  by_hand.prior_scale_freedom = 0.0;
  const auto poses = keyframe_poses(measured);
  EXPECT_EQ(poses, keyframe_poses(by_hand));
  EXPECT_NE(poses, keyframe_poses(TestOptions()));
}

// A prior with a hole that moves from frame to frame (a sensor's dropout): the global BA's
// fusion gives each keyframe's hole the neighbours' priors, and the depth there comes out closer
// to the truth than from the flow alone (1.10% against 1.40% here).
TEST(Slam, PriorFusionFillsAKeyframesHolesFromItsNeighbours) {
  Rng rng = testing::TestRng();
  const Sequence s = MakeSequence(30, rng);
  const int hole = 64, y0 = 64;  // input px: 8×8 cells of the 24×24 grid
  auto hole_x = [&](int k) { return 16 + (k * 37) % (192 - hole - 32); };
  // Median over the keyframes of the median relative error inside each one's own hole, each
  // keyframe's median scale removed.
  auto hole_error = [&](bool fill) {
    SlamOptions o = TestOptions();
    o.prior_kind = DepthPriorKind::kMeasured;
    o.prior_fusion_fills_holes = fill;
    Slam slam(s.camera, o);
    for (size_t k = 0; k < s.images.size(); ++k) {
      cv::Mat prior = s.depths[k] * 10.0;
      prior(cv::Rect(hole_x(static_cast<int>(k)), y0, hole, hole)).setTo(0);
      slam.Track({s.images[k], prior, {}, s.t_ns[k], {}});
    }
    slam.Finish();
    std::vector<double> per_keyframe;
    for (const KeyframeResult& kf : slam.keyframes()) {
      const std::vector<double> ratio = DepthRatios(kf, s);
      std::vector<double> all(ratio);
      const double scale = Median(all);
      std::vector<double> err;
      const int cx = hole_x(kf.frame_index) / 8, cy = y0 / 8;
      for (int y = cy + 1; y < cy + hole / 8 - 1; ++y)  // cells wholly inside, one in
        for (int x = cx + 1; x < cx + hole / 8 - 1; ++x)
          err.push_back(std::abs(ratio[y * kf.inv_depth.cols + x] / scale - 1.0));
      per_keyframe.push_back(Median(err));
    }
    return Median(per_keyframe);
  };
  const double without = hole_error(false), with = hole_error(true);
  EXPECT_LT(with, 0.85 * without) << "with " << with << ", without " << without;
  EXPECT_LT(with, 0.02);
}

// The frontend's edge measurements, the global BA's correspondences and the non-keyframe
// refinement run on several threads; the result is the same as on one.
TEST(Slam, ThreadsDoNotChangeTheResult) {
  Rng rng = testing::TestRng();
  const Sequence s = MakeSequence(30, rng);
  SlamOptions one = TestOptions(), two = TestOptions();
  one.finish_threads = one.frontend_threads = 1;
  two.finish_threads = two.frontend_threads = 2;
  Slam a(s.camera, one), b(s.camera, two);
  for (size_t k = 0; k < s.images.size(); ++k) a.Track({s.images[k], {}, {}, s.t_ns[k], {}});
  for (size_t k = 0; k < s.images.size(); ++k) b.Track({s.images[k], {}, {}, s.t_ns[k], {}});
  a.Finish();
  b.Finish();
  const Trajectory ta = a.trajectory(), tb = b.trajectory();  // by value: keep them alive
  const auto& pa = ta.poses();
  const auto& pb = tb.poses();
  ASSERT_EQ(pa.size(), pb.size());
  ASSERT_EQ(pa.size(), s.images.size());
  for (size_t k = 0; k < pa.size(); ++k) {
    EXPECT_EQ(pa[k].t_ns, pb[k].t_ns);
    EXPECT_EQ(pa[k].pose.translation(), pb[k].pose.translation()) << "frame " << k;
    EXPECT_EQ(pa[k].pose.rotation().coeffs(), pb[k].pose.rotation().coeffs()) << "frame " << k;
  }
  const auto ka = a.keyframes(), kb = b.keyframes();
  ASSERT_EQ(ka.size(), kb.size());
  for (size_t k = 0; k < ka.size(); ++k)
    EXPECT_EQ(cv::norm(ka[k].inv_depth, kb[k].inv_depth, cv::NORM_INF), 0.0);
}

TEST(Slam, BadFramesAreReportedLostAndDoNotBreakTracking) {
  Rng rng = testing::TestRng();
  const Sequence s = MakeSequence(50, rng);
  SlamOptions o = TestOptions();
  Slam slam(s.camera, o);
  std::vector<int> expected_lost;
  for (size_t k = 0; k < s.images.size(); ++k) {
    cv::Mat img = s.images[k];
    if (k == 20 || k == 21) {
      img = cv::Mat::zeros(img.size(), img.type());  // black frames
      expected_lost.push_back(k);
    } else if (k == 30) {
      cv::GaussianBlur(img, img, cv::Size(0, 0), 12.0);  // heavily blurred
      expected_lost.push_back(k);
    }
    slam.Track({img, {}, {}, s.t_ns[k], {}});
    if (k == 35) {  // a repeated frame (new timestamp, same image)
      slam.Track({img, {}, {}, s.t_ns[k] + 1000, {}});
    }
  }
  slam.Finish();
  const auto& res = slam.frame_results();
  ASSERT_EQ(res.size(), 51u);
  for (int k : expected_lost) EXPECT_EQ(res[k].status, TrackingStatus::kLost) << "frame " << k;
  int lost = 0;
  for (const auto& r : res) lost += r.status == TrackingStatus::kLost;
  EXPECT_EQ(lost, static_cast<int>(expected_lost.size()));
  EXPECT_EQ(slam.num_restarts(), 0);
  const Ate ate = ComputeAte(slam.trajectory(), s, true);
  EXPECT_LT(ate.rmse, 0.03 * ate.path);
}

TEST(Slam, SuddenJumpIsLostThenRestarts) {
  Rng rng = testing::TestRng();
  Sequence s = MakeSequence(30, rng);
  Rng rng2(99);
  const Sequence other = MakeSequence(30, rng2);  // a different scene: the view jumps
  SlamOptions o = TestOptions();
  o.max_lost_before_restart = 5;
  Slam slam(s.camera, o);
  for (int k = 0; k < 15; ++k) slam.Track({s.images[k], {}, {}, s.t_ns[k], {}});
  for (int k = 15; k < 30; ++k) slam.Track({other.images[k], {}, {}, s.t_ns[k], {}});
  slam.Finish();
  const auto& res = slam.frame_results();
  EXPECT_EQ(res[15].status, TrackingStatus::kLost);
  EXPECT_GE(slam.num_restarts(), 1);
  // After the restart the new segment tracks again.
  EXPECT_EQ(res.back().status, TrackingStatus::kOk);
  bool new_segment = false;
  for (const auto& kf : slam.keyframes()) new_segment |= kf.segment > 0;
  EXPECT_TRUE(new_segment);
}

TEST(Slam, ThreadedModeMatchesSequential) {
  Rng rng = testing::TestRng();
  const Sequence s = MakeSequence(25, rng);
  SlamOptions o = TestOptions();
  o.global_ba = false;
  o.frontend_ba.parallel = false;
  Slam a(s.camera, o);
  o.threaded = true;
  Slam b(s.camera, o);
  for (size_t k = 0; k < s.images.size(); ++k) {
    a.Track({s.images[k], {}, {}, s.t_ns[k], {}});
    b.Track({s.images[k], {}, {}, s.t_ns[k], {}});
  }
  a.Finish();
  b.Finish();
  ASSERT_EQ(a.keyframes().size(), b.keyframes().size());
  for (size_t k = 0; k < a.keyframes().size(); ++k)
    EXPECT_LT(
        (a.keyframes()[k].world_from_cam.Inverse() * b.keyframes()[k].world_from_cam).Log().norm(),
        1e-9);
}

}  // namespace
}  // namespace perseus::slam

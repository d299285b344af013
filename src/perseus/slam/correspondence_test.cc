#include "perseus/slam/correspondence.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "perseus/geometry/so3.h"
#include "perseus/slam/synthetic_scene.h"
#include "perseus/util/testing.h"

namespace perseus::slam {
namespace {

// Inverse depth on the grid, sampled from a rendered z-depth at the grid pixel centres.
std::vector<float> GridInverseDepth(const cv::Mat& depth, const GridCamera& grid, int stride) {
  std::vector<float> rho(grid.size());
  for (int v = 0, p = 0; v < grid.height; ++v)
    for (int u = 0; u < grid.width; ++u, ++p) {
      cv::Mat patch;
      cv::getRectSubPix(depth, cv::Size(1, 1),
                        cv::Point2f((u + 0.5f) * stride - 0.5f, (v + 0.5f) * stride - 0.5f), patch);
      rho[p] = 1.0f / patch.at<float>(0, 0);
    }
  return rho;
}

struct Pair {
  GridCamera grid;
  SE3 T0, T1;
  cv::Mat img0, img1, depth0, depth1;
  std::vector<float> rho0;
};

Pair MakePair(Rng& rng, const SE3& T1, double contrast = 1.0) {
  SyntheticSceneOptions so;
  so.contrast = contrast;
  SyntheticScene scene(so, rng);
  const PinholeCamera cam(192, 192, 110, 110, 95.5, 95.5);
  Pair p;
  p.grid = GridCamera::FromInput(192, 192, 110, 110, 95.5, 95.5, 8);
  p.T1 = T1;
  scene.Render(cam, p.T0, &p.img0, &p.depth0);
  scene.Render(cam, p.T1, &p.img1, &p.depth1);
  p.rho0 = GridInverseDepth(p.depth0, p.grid, 8);
  return p;
}

// A mostly forward pair (10% of the depth) with both frames made at the default options and a
// prediction whose inverse depth is `rho_scale` times the truth: a residual flow to search.
struct ForwardEdge {
  Pair pair;
  CorrespondenceOptions options;
  CorrespondenceFrame f0, f1;
  std::vector<float> rho_bad;
};

ForwardEdge MakeForwardEdge(Rng& rng, float rho_scale) {
  ForwardEdge e;
  e.pair = MakePair(rng, SE3(so3::Exp(Vec3(0.02, 0.0, 0.0)), Vec3(0.2, 0.05, 0.5)));
  e.f0 = MakeCorrespondenceFrame(e.pair.img0, cv::Mat(), e.pair.grid, e.options);
  e.f1 = MakeCorrespondenceFrame(e.pair.img1, cv::Mat(), e.pair.grid, e.options);
  e.rho_bad = e.pair.rho0;
  for (float& r : e.rho_bad) r *= rho_scale;
  return e;
}

// The edge 0→1 of a pair measured with `options` from inverse depth `rho` (frame 1's valid mask
// `valid1`, empty = all valid).
EdgeMeasurement MeasureEdge(const Pair& p, const CorrespondenceOptions& options, const float* rho,
                            const cv::Mat& valid1 = cv::Mat()) {
  auto est = CreateFlowCorrespondence(p.grid, options);
  const CorrespondenceFrame f0 = MakeCorrespondenceFrame(p.img0, cv::Mat(), p.grid, options);
  const CorrespondenceFrame f1 = MakeCorrespondenceFrame(p.img1, valid1, p.grid, options);
  return est->Estimate(f0, f1, p.T0, p.T1, rho);
}

struct Errors {
  double median = 0, fraction_weighted = 0;
};

Errors TargetErrors(const EdgeMeasurement& m, const std::vector<Eigen::Vector2f>& truth) {
  std::vector<double> e;
  int weighted = 0;
  for (size_t p = 0; p < truth.size(); ++p) {
    if (m.weight[p].minCoeff() <= 0.1 || !std::isfinite(truth[p].x())) continue;
    ++weighted;
    e.push_back((m.target[p] - truth[p]).norm());
  }
  Errors out;
  if (e.empty()) return out;
  std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
  out.median = e[e.size() / 2];
  out.fraction_weighted = double(weighted) / truth.size();
  return out;
}

TEST(CorrespondenceOptions, DefaultsAreValid) { EXPECT_TRUE(CorrespondenceOptions().Check()); }

TEST(FrameDistance, ZeroForSamePoseAndGrowsWithMotion) {
  GridCamera g{24, 24, 14, 14, 11.5, 11.5};
  std::vector<float> rho(g.size(), 1.0f);
  const SE3 T0;
  EXPECT_NEAR(FrameDistance(g, T0, T0, rho.data()), 0.0, 1e-12);
  const SE3 a(Mat3::Identity(), Vec3(0.05, 0, 0)), b(Mat3::Identity(), Vec3(0.1, 0, 0));
  // Sideways motion t at inverse depth 1 moves every pixel by fx·t.
  EXPECT_NEAR(FrameDistance(g, T0, a, rho.data()), 14 * 0.05, 1e-9);
  EXPECT_GT(FrameDistance(g, T0, b, rho.data()), FrameDistance(g, T0, a, rho.data()));
  // Past the wall: too few valid projections.
  const SE3 c(Mat3::Identity(), Vec3(0, 0, 1.5));
  EXPECT_EQ(FrameDistance(g, T0, c, rho.data()), 1000.0);
}

TEST(FlowCorrespondence, ExactGeometryGivesExactTargets) {
  Rng rng = testing::TestRng();
  const Pair p = MakePair(rng, SE3(so3::Exp(Vec3(0.01, -0.02, 0.01)), Vec3(0.1, 0.05, 0.3)));
  CorrespondenceOptions o;
  auto est = CreateFlowCorrespondence(p.grid, o);
  const CorrespondenceFrame f0 = MakeCorrespondenceFrame(p.img0, cv::Mat(), p.grid, o);
  const CorrespondenceFrame f1 = MakeCorrespondenceFrame(p.img1, cv::Mat(), p.grid, o);
  const EdgeMeasurement m = est->Estimate(f0, f1, p.T0, p.T1, p.rho0.data());
  const auto truth = PredictTargets(p.grid, p.T0, p.T1, p.rho0.data());
  const Errors e = TargetErrors(m, truth);
  EXPECT_LT(e.median, 0.05);  // grid pixels (0.2 working pixels)
  EXPECT_GT(e.fraction_weighted, 0.7);
  EXPECT_GT(m.confident_fraction, 0.6);
}

// The DIS parameters can be set one by one over the preset (the flow-bias tool sweeps them): the
// targets change, and stay exact on a clean pair; values DIS cannot take are refused.
TEST(FlowCorrespondence, DisOverridesReachTheFlowAndKeepItExact) {
  Rng rng = testing::TestRng();
  const Pair p = MakePair(rng, SE3(so3::Exp(Vec3(0.01, -0.02, 0.01)), Vec3(0.1, 0.05, 0.3)));
  const auto truth = PredictTargets(p.grid, p.T0, p.T1, p.rho0.data());
  auto measure = [&](const CorrespondenceOptions& o) {
    EXPECT_TRUE(o.Check());
    auto est = CreateFlowCorrespondence(p.grid, o);
    const CorrespondenceFrame f0 = MakeCorrespondenceFrame(p.img0, cv::Mat(), p.grid, o);
    const CorrespondenceFrame f1 = MakeCorrespondenceFrame(p.img1, cv::Mat(), p.grid, o);
    return est->Estimate(f0, f1, p.T0, p.T1, p.rho0.data());
  };
  CorrespondenceOptions preset, tuned;
  tuned.dis_finest_scale = 0;
  tuned.dis_patch_size = 6;
  tuned.dis_variational_iterations = 0;
  const EdgeMeasurement a = measure(preset), b = measure(tuned);
  double largest_change = 0;
  for (size_t k = 0; k < a.target.size(); ++k)
    if (a.target[k].allFinite() && b.target[k].allFinite())
      largest_change = std::max<double>(largest_change, (a.target[k] - b.target[k]).norm());
  EXPECT_GT(largest_change, 1e-3);
  EXPECT_LT(TargetErrors(b, truth).median, 0.05);
  CorrespondenceOptions bad;
  bad.dis_patch_size = 1;
  EXPECT_FALSE(bad.Check());
  bad = CorrespondenceOptions();
  bad.dis_finest_scale = -2;
  EXPECT_FALSE(bad.Check());
}

TEST(FlowCorrespondence, WarpFlowComposeCorrectsAWrongPrediction) {
  // Forward motion of 10% of the depth (mostly zoom) with a prediction off by 15% in scale plus a
  // smooth error: the composed targets must be far better than the prediction.
  Rng rng = testing::TestRng();
  const Pair p = MakePair(rng, SE3(so3::Exp(Vec3(0.02, 0.0, 0.0)), Vec3(0.2, 0.05, 0.5)));
  std::vector<float> rho_bad = p.rho0;
  for (int v = 0, k = 0; v < p.grid.height; ++v)
    for (int u = 0; u < p.grid.width; ++u, ++k)
      rho_bad[k] *= static_cast<float>(1.15 + 0.1 * std::sin(0.3 * u) * std::cos(0.2 * v));
  CorrespondenceOptions o;
  auto est = CreateFlowCorrespondence(p.grid, o);
  const CorrespondenceFrame f0 = MakeCorrespondenceFrame(p.img0, cv::Mat(), p.grid, o);
  const CorrespondenceFrame f1 = MakeCorrespondenceFrame(p.img1, cv::Mat(), p.grid, o);
  const auto truth = PredictTargets(p.grid, p.T0, p.T1, p.rho0.data());
  const auto predicted = PredictTargets(p.grid, p.T0, p.T1, rho_bad.data());
  std::vector<double> pred_err;
  for (size_t k = 0; k < truth.size(); ++k) pred_err.push_back((predicted[k] - truth[k]).norm());
  std::sort(pred_err.begin(), pred_err.end());
  const EdgeMeasurement m = est->Estimate(f0, f1, p.T0, p.T1, rho_bad.data());
  const Errors e = TargetErrors(m, truth);
  EXPECT_GT(pred_err[pred_err.size() / 2], 0.3);
  std::printf("prediction median %.3f, composed median %.3f grid px, weighted %.2f\n",
              pred_err[pred_err.size() / 2], e.median, e.fraction_weighted);
  EXPECT_LT(e.median, 0.1) << "prediction median error " << pred_err[pred_err.size() / 2];
  EXPECT_GT(e.fraction_weighted, 0.5);
}

// One estimator serves every edge in turn: an edge's measurement must not depend on the edges
// measured before it (OpenCV's DIS would start from whatever flow its output buffer holds).
TEST(FlowCorrespondence, AnEdgeDoesNotDependOnThePreviousEdge) {
  Rng rng = testing::TestRng();
  const ForwardEdge edge = MakeForwardEdge(rng, 1.2f);
  const Pair& p = edge.pair;
  const CorrespondenceOptions& o = edge.options;
  const CorrespondenceFrame &f0 = edge.f0, &f1 = edge.f1;
  const std::vector<float>& rho_bad = edge.rho_bad;
  auto fresh = CreateFlowCorrespondence(p.grid, o);
  const EdgeMeasurement alone = fresh->Estimate(f0, f1, p.T0, p.T1, p.rho0.data());
  auto used = CreateFlowCorrespondence(p.grid, o);
  used->Estimate(f0, f1, p.T0, p.T1, rho_bad.data());  // a large residual flow first
  used->Estimate(f1, f0, p.T1, p.T0, p.rho0.data());
  const EdgeMeasurement after = used->Estimate(f0, f1, p.T0, p.T1, p.rho0.data());
  ASSERT_EQ(alone.target.size(), after.target.size());
  auto same = [](const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
    return (a.array() == b.array() || (a.array().isNaN() && b.array().isNaN())).all();
  };
  for (size_t k = 0; k < alone.target.size(); ++k) {
    ASSERT_TRUE(same(alone.target[k], after.target[k]))
        << "grid pixel " << k << ": " << alone.target[k].transpose() << " vs "
        << after.target[k].transpose();
    ASSERT_TRUE(same(alone.weight[k], after.weight[k])) << "grid pixel " << k;
  }
}

// A warm start that holds nothing is a search from zero; afterwards it holds the search's flows,
// and a search of the same edge started from them lands as well as the first.
TEST(FlowCorrespondence, WarmStartKeepsTheFlowsOfTheLastSearch) {
  Rng rng = testing::TestRng();
  const ForwardEdge edge = MakeForwardEdge(rng, 1.15f);
  const Pair& p = edge.pair;
  const CorrespondenceFrame &f0 = edge.f0, &f1 = edge.f1;
  const std::vector<float>& rho_bad = edge.rho_bad;
  auto est = CreateFlowCorrespondence(p.grid, edge.options);
  const EdgeMeasurement cold = est->Estimate(f0, f1, p.T0, p.T1, rho_bad.data());
  ResidualFlow warm;
  const EdgeMeasurement first = est->Estimate(f0, f1, p.T0, p.T1, rho_bad.data(), &warm);
  for (size_t k = 0; k < cold.target.size(); ++k) {
    if (std::isnan(cold.target[k].x())) continue;
    ASSERT_EQ(cold.target[k], first.target[k]) << "grid pixel " << k;
  }
  ASSERT_EQ(warm.forward.size(), f0.gray.size());
  ASSERT_EQ(warm.forward.type(), CV_32FC2);
  EXPECT_GT(cv::norm(warm.forward, cv::NORM_L1), 0.0);  // a wrong prediction leaves residual flow
  const auto truth = PredictTargets(p.grid, p.T0, p.T1, p.rho0.data());
  const EdgeMeasurement again = est->Estimate(f0, f1, p.T0, p.T1, rho_bad.data(), &warm);
  const Errors e_first = TargetErrors(first, truth), e_again = TargetErrors(again, truth);
  EXPECT_LT(e_again.median, 1.5 * e_first.median + 0.02);
  EXPECT_GT(e_again.fraction_weighted, 0.5);
}

// A search without a warm start starts from zero even right after a warm-started one (OpenCV's
// DIS offers the last initial flow it was given to every later search unless it is renewed): the
// tracker clears its warm start when it changes keyframe.
TEST(FlowCorrespondence, ASearchFromZeroAfterAWarmStartIsFromZero) {
  Rng rng = testing::TestRng();
  const ForwardEdge edge = MakeForwardEdge(rng, 1.2f);
  const Pair& p = edge.pair;
  const CorrespondenceFrame &f0 = edge.f0, &f1 = edge.f1;
  auto fresh = CreateFlowCorrespondence(p.grid, edge.options);
  const EdgeMeasurement alone = fresh->Estimate(f0, f1, p.T0, p.T1, p.rho0.data());
  auto used = CreateFlowCorrespondence(p.grid, edge.options);
  ResidualFlow warm;
  used->Estimate(f0, f1, p.T0, p.T1, edge.rho_bad.data(), &warm);
  used->Estimate(f0, f1, p.T0, p.T1, edge.rho_bad.data(), &warm);  // from the flows just found
  ASSERT_GT(cv::norm(warm.forward, cv::NORM_L1), 0.0);
  const EdgeMeasurement after = used->Estimate(f0, f1, p.T0, p.T1, p.rho0.data());
  ASSERT_EQ(alone.target.size(), after.target.size());
  int compared = 0;
  for (size_t k = 0; k < alone.target.size(); ++k) {
    ASSERT_EQ(std::isnan(alone.target[k].x()), std::isnan(after.target[k].x())) << k;
    if (std::isnan(alone.target[k].x())) continue;
    ASSERT_EQ(alone.target[k], after.target[k]) << "grid pixel " << k;
    ASSERT_EQ(alone.weight[k], after.weight[k]) << "grid pixel " << k;
    ++compared;
  }
  EXPECT_GT(compared, static_cast<int>(alone.target.size()) / 2);
}

// The second view lit differently by a smooth gain field (the tip light nearer one side, a
// different exposure): on gain-normalised images the flow is not pulled along the gain's
// gradient.
TEST(FlowCorrespondence, GainNormalisationRemovesTheBiasOfASmoothLightingChange) {
  Rng rng = testing::TestRng();
  Pair p = MakePair(rng, SE3(so3::Exp(Vec3(0.0, 0.01, 0.0)), Vec3(0.15, 0.05, 0.3)), 0.5);
  cv::Mat lit;
  p.img1.convertTo(lit, CV_32FC3);
  for (int y = 0; y < lit.rows; ++y)
    for (int x = 0; x < lit.cols; ++x)
      lit.at<cv::Vec3f>(y, x) *= 0.55f + 0.9f * static_cast<float>(x * x) / (lit.cols * lit.cols);
  lit.convertTo(p.img1, CV_8UC3);
  const auto truth = PredictTargets(p.grid, p.T0, p.T1, p.rho0.data());
  std::vector<float> rho_bad = p.rho0;
  for (float& r : rho_bad) r *= 1.1f;
  auto errors = [&](double sigma) {
    CorrespondenceOptions o;
    o.flow_normalization_sigma = sigma;
    return TargetErrors(MeasureEdge(p, o, rho_bad.data()), truth);
  };
  const Errors plain = errors(0.0), normalised = errors(8.0);
  std::printf("smooth gain change: median target error %.3f grid px plain, %.3f normalised\n",
              plain.median, normalised.median);
  EXPECT_LT(normalised.median, 0.5 * plain.median);
  EXPECT_LT(normalised.median, 0.05);
  EXPECT_GT(normalised.fraction_weighted, 0.5);
}

// The light at the tip: brightness falls off with the squared distance. Undoing it
// (light_falloff_gamma) at the exact geometry must keep the targets of a forward motion where they
// are. (On this well-textured wall the fall-off does not bias the plain flow either; on the
// simulator's phantoms it does, see slam/README.md and perseus_slam_flow_bias.)
TEST(FlowCorrespondence, UndoingTheLightFalloffKeepsExactTargets) {
  Rng rng = testing::TestRng();
  Pair p = MakePair(rng, SE3(Mat3::Identity(), Vec3(0.02, 0.0, 0.35)), 0.6);
  const double gamma = 2.2;
  for (auto [img, depth] : {std::pair{&p.img0, &p.depth0}, std::pair{&p.img1, &p.depth1}}) {
    cv::Mat out(img->size(), CV_8UC3);
    for (int y = 0; y < img->rows; ++y)
      for (int x = 0; x < img->cols; ++x) {
        const double px = (x - 95.5) / 110.0, py = (y - 95.5) / 110.0;
        const double d2 = std::pow(depth->at<float>(y, x), 2) * (1 + px * px + py * py);
        for (int c = 0; c < 3; ++c) {
          const double linear = std::pow(img->at<cv::Vec3b>(y, x)[c] / 255.0, gamma) * 0.6 / d2;
          out.at<cv::Vec3b>(y, x)[c] =
              cv::saturate_cast<uchar>(255.0 * std::pow(std::min(1.0, linear), 1 / gamma));
        }
      }
    *img = out;
  }
  const auto truth = PredictTargets(p.grid, p.T0, p.T1, p.rho0.data());
  auto share_of_motion = [&](double falloff_gamma) {
    CorrespondenceOptions o;
    o.light_falloff_gamma = falloff_gamma;
    const EdgeMeasurement m = MeasureEdge(p, o, p.rho0.data());
    double along = 0, norm2 = 0;
    for (int v = 0, k = 0; v < p.grid.height; ++v)
      for (int u = 0; u < p.grid.width; ++u, ++k) {
        if (m.weight[k].minCoeff() < 0.3 || !truth[k].allFinite()) continue;
        const Eigen::Vector2d d = (truth[k] - Eigen::Vector2f(u, v)).cast<double>();
        along += (m.target[k] - Eigen::Vector2f(u, v)).cast<double>().dot(d);
        norm2 += d.squaredNorm();
      }
    return norm2 > 0 ? along / norm2 : 0.0;
  };
  const double plain = share_of_motion(0.0), undone = share_of_motion(gamma);
  std::printf(
      "fall-off of a light at the camera: targets carry %.4f of the motion, %.4f with "
      "the fall-off undone\n",
      plain, undone);
  EXPECT_NEAR(plain, 1.0, 0.02);
  EXPECT_NEAR(undone, 1.0, 0.02);
}

TEST(PhotometricTerm, AlignsAPerturbedPoseWithExactDepth) {
  // Motion-only BA with the dense photometric term alone (no flow) pulls a perturbed pose back.
  Rng rng = testing::TestRng();
  const SE3 T1(so3::Exp(Vec3(0.01, -0.01, 0.0)), Vec3(0.1, 0.03, 0.2));
  const Pair p = MakePair(rng, T1);
  CorrespondenceOptions o;
  const CorrespondenceFrame f0 = MakeCorrespondenceFrame(p.img0, cv::Mat(), p.grid, o);
  const CorrespondenceFrame f1 = MakeCorrespondenceFrame(p.img1, cv::Mat(), p.grid, o);
  const PhotometricImage ph0 = MakePhotometricImage(f0, p.grid, o);
  const PhotometricImage ph1 = MakePhotometricImage(f1, p.grid, o);
  ASSERT_GT(ph0.pixels.size(), 1000u);
  SE3 pose0 = p.T0;
  SE3 pose1 = SE3::Exp((Vec6() << 0.01, -0.01, 0.02, 0.004, 0.003, -0.003).finished()) * T1;
  const double e0 = (pose1.Inverse() * T1).Log().norm();
  std::vector<float> rho0 = p.rho0, dummy(p.grid.size(), 1.0f);
  std::vector<BAKeyframe> kfs = {{&pose0, rho0.data(), nullptr, true, true},
                                 {&pose1, dummy.data(), nullptr, false, true}};
  BAEdge e;
  e.i = 0;
  e.j = 1;
  e.photo_i = &ph0;
  e.photo_j = &ph1;
  DenseBAOptions ba;
  ba.iterations = 15;
  ba.photometric_weight = 1.0;
  ba.pose_diagonal = 1e-6;
  ba.adaptive_damping = true;
  const DenseBASummary s = RunDenseBA(p.grid, kfs, {e}, ba);
  const double e1 = (pose1.Inverse() * T1).Log().norm();
  std::printf("photometric pose error %.5f -> %.5f (cost %.3g -> %.3g)\n", e0, e1, s.initial_cost,
              s.final_cost);
  EXPECT_LT(e1, 0.2 * e0);
}

// The edge of an unlit (black) region is a brightness edge of the light, not of the tissue: with
// dark_level the photometric term takes no pixel within dark_radius of a dark pixel, while the
// black surround outside the valid mask does not count as dark.
TEST(PhotometricTerm, SkipsPixelsBesideTheUnlitLumen) {
  Rng rng = testing::TestRng();
  Pair p = MakePair(rng, SE3());
  cv::circle(p.img0, cv::Point(110, 100), 30, cv::Scalar(0, 0, 0), cv::FILLED);  // the far lumen
  cv::Mat valid(p.img0.size(), CV_8U, cv::Scalar(255));
  valid.colRange(0, 20).setTo(0);
  p.img0.colRange(0, 20).setTo(cv::Scalar(0, 0, 0));  // the black surround of the aperture
  CorrespondenceOptions off, on;
  on.dark_level = 8;
  on.dark_radius = 2;
  EXPECT_TRUE(on.Check());
  const CorrespondenceFrame f = MakeCorrespondenceFrame(p.img0, valid, p.grid, off);
  auto near = [&](const PhotometricImage& img, bool dark) {
    int n = 0;
    for (const auto& px : img.pixels) {
      bool hit = false;
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          const int x = static_cast<int>(px.x) + dx, y = static_cast<int>(px.y) + dy;
          if (x < 0 || y < 0 || x >= f.gray.cols || y >= f.gray.rows) continue;
          const bool inside = f.valid.at<uchar>(y, x) != 0;
          if (dark ? inside && f.gray.at<uchar>(y, x) < 8 : !inside) hit = true;
        }
      n += hit;
    }
    return n;
  };
  const PhotometricImage a = MakePhotometricImage(f, p.grid, off);
  const PhotometricImage b = MakePhotometricImage(f, p.grid, on);
  EXPECT_GT(near(a, true), 20);  // the lumen's rim has the strongest gradients of the image
  EXPECT_EQ(near(b, true), 0);
  EXPECT_GT(near(a, false), 0);
  EXPECT_EQ(near(b, false), near(a, false));
  EXPECT_LT(b.pixels.size(), a.pixels.size());
  CorrespondenceOptions bad;
  bad.dark_level = 256;
  EXPECT_FALSE(bad.Check());
}

// Cells near the rim of j's valid region (forward motion carries their pixels out of it): the
// black surround of the flow images was an edge the flow followed, and the mean of a cell's kept
// pixels' targets lies on their side of the cell; both put the targets near the rim inwards,
// which shortens forward motion. The surround is now neutral; `cell_mean_correction` gives each
// cell its centre's target.
TEST(FlowCorrespondence, TargetsNearTheRimOfTheValidRegionAreNotPulledInwards) {
  Rng rng = testing::TestRng();
  const Pair p = MakePair(rng, SE3(Mat3::Identity(), Vec3(0.0, 0.0, 0.3)));
  cv::Mat valid1(p.img1.size(), CV_8U, cv::Scalar(0));
  const double radius_px = 76.0;
  cv::circle(valid1, cv::Point(96, 96), static_cast<int>(radius_px), cv::Scalar(255), cv::FILLED);
  const auto truth = PredictTargets(p.grid, p.T0, p.T1, p.rho0.data());
  // Cells whose targets lie in a band at the rim of j's circle (radius in grid pixels).
  const double rim = radius_px / 8.0;
  const Eigen::Vector2f centre(static_cast<float>(p.grid.cx), static_cast<float>(p.grid.cy));
  struct RimErrors {
    size_t cells = 0;
    double median = 0, radial = 0;
  };
  auto rim_errors = [&](bool cell_mean_correction) {
    CorrespondenceOptions o;
    o.cell_mean_correction = cell_mean_correction;
    const EdgeMeasurement m = MeasureEdge(p, o, p.rho0.data(), valid1);
    RimErrors r;
    std::vector<double> err;
    for (int k = 0; k < p.grid.size(); ++k) {
      if (m.weight[k].minCoeff() <= 0 || !truth[k].allFinite()) continue;
      const Eigen::Vector2f out = truth[k] - centre;
      if (out.norm() < rim - 2.5 || out.norm() > rim + 0.8) continue;
      r.radial += (m.target[k] - truth[k]).dot(out.normalized());
      err.push_back((m.target[k] - truth[k]).norm());
    }
    r.cells = err.size();
    if (err.empty()) return r;
    std::sort(err.begin(), err.end());
    r.median = err[err.size() / 2];
    r.radial /= err.size();
    return r;
  };
  const RimErrors mean_target = rim_errors(false), corrected = rim_errors(true);
  std::printf(
      "rim cells: %zu, median error %.3f / %.3f, mean radial %+.3f / %+.3f grid px "
      "(mean target / centre + mean correction)\n",
      mean_target.cells, mean_target.median, corrected.median, mean_target.radial,
      corrected.radial);
  // With the black surround (mean target): 23 cells kept, median 0.52, radial −0.46.
  ASSERT_GE(mean_target.cells, 60u);
  EXPECT_LT(mean_target.median, 0.3);
  EXPECT_GT(mean_target.radial, -0.4);
  EXPECT_LT(corrected.median, 0.2);
  EXPECT_GT(corrected.radial, -0.27);
  EXPECT_LT(std::abs(corrected.radial), std::abs(mean_target.radial));
}

TEST(FlowCorrespondence, MasksInvalidPixelsAndHighlights) {
  Rng rng = testing::TestRng();
  Pair p = MakePair(rng, SE3(Mat3::Identity(), Vec3(0.05, 0.0, 0.1)));
  cv::Mat valid(p.img0.size(), CV_8U, cv::Scalar(255));
  valid.colRange(0, 96).setTo(0);  // left half of keyframe 0 invalid
  cv::rectangle(p.img0, cv::Rect(120, 120, 40, 40), cv::Scalar(255, 255, 255), cv::FILLED);
  CorrespondenceOptions o;
  auto est = CreateFlowCorrespondence(p.grid, o);
  const CorrespondenceFrame f0 = MakeCorrespondenceFrame(p.img0, valid, p.grid, o);
  const CorrespondenceFrame f1 = MakeCorrespondenceFrame(p.img1, cv::Mat(), p.grid, o);
  const EdgeMeasurement m = est->Estimate(f0, f1, p.T0, p.T1, p.rho0.data());
  double left = 0, spec = 0, right = 0;
  for (int v = 0, k = 0; v < p.grid.height; ++v)
    for (int u = 0; u < p.grid.width; ++u, ++k) {
      const double w = m.weight[k].sum();
      if (u < 12) left += w;
      if (u >= 16 && u < 19 && v >= 16 && v < 19) spec += w;  // inside the saturated square
      if (u >= 12 && v < 12) right += w;
    }
  EXPECT_EQ(left, 0.0);
  EXPECT_EQ(spec, 0.0);
  EXPECT_GT(right, 0.0);
}

}  // namespace
}  // namespace perseus::slam

#include "perseus/slam/dense_ba.h"

#include <functional>

#include <gtest/gtest.h>

#include "perseus/geometry/numerical_derivative.h"
#include "perseus/geometry/so3.h"
#include "perseus/slam/synthetic_ba_problem.h"
#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus::slam {
namespace {

double MaxPoseError(const std::vector<SE3>& a, const std::vector<SE3>& b) {
  double err = 0;
  for (size_t k = 0; k < a.size(); ++k) err = std::max(err, (a[k].Inverse() * b[k]).Log().norm());
  return err;
}

double MaxDepthError(const std::vector<std::vector<float>>& a,
                     const std::vector<std::vector<float>>& b) {
  double err = 0;
  for (size_t k = 0; k < a.size(); ++k)
    for (size_t p = 0; p < a[k].size(); ++p)
      err = std::max(err, double(std::abs(a[k][p] - b[k][p])));
  return err;
}

void Perturb(SyntheticBAProblem* P, int num_fixed, double pose_sigma, double depth_sigma,
             Rng& rng) {
  for (size_t k = num_fixed; k < P->poses.size(); ++k)
    P->poses[k] = SE3::Exp(rng.NormalVector<6>(pose_sigma)) * P->poses[k];
  for (auto& d : P->depths)
    for (float& r : d) r *= static_cast<float>(1.0 + rng.Normal(0, depth_sigma));
}

TEST(DenseBAOptions, DefaultsAreValid) { EXPECT_TRUE(DenseBAOptions().Check()); }

TEST(GridCamera, FromInputMapsPixelCentres) {
  const GridCamera g = GridCamera::FromInput(384, 384, 200, 210, 191.5, 191.5, 8);
  EXPECT_EQ(g.width, 48);
  EXPECT_EQ(g.height, 48);
  EXPECT_DOUBLE_EQ(g.fx, 25);
  EXPECT_DOUBLE_EQ(g.cx, 23.5);  // the image centre stays the grid centre
  EXPECT_THROW(GridCamera::FromInput(383, 384, 200, 200, 191, 191, 8), perseus::Error);
}

TEST(DenseBA, ProjectionJacobiansMatchNumericalDerivatives) {
  Rng rng = testing::TestRng();
  GridCamera cam{48, 48, 25, 26, 23.5, 22.5};
  for (int trial = 0; trial < 20; ++trial) {
    const SE3 Ti = SE3::Exp(rng.NormalVector<6>(0.3));
    const SE3 Tj = SE3::Exp(Vec6(rng.NormalVector<6>(0.1))) * Ti;
    const double u = rng.Uniform(0, 47), v = rng.Uniform(0, 47), rho = rng.Uniform(0.5, 2.0);
    ProjectionJacobians pj;
    ASSERT_TRUE(ProjectGridPixel(cam, Ti, Tj, u, v, rho, 0.25, &pj));
    auto project = [&](const SE3& a, const SE3& b, double r) {
      ProjectionJacobians out;
      EXPECT_TRUE(ProjectGridPixel(cam, a, b, u, v, r, 0.25, &out));
      return out.pi;
    };
    const Eigen::Matrix<double, 2, 6> Ji = NumericalJacobian<2, 6>(
        [&](const Vec6& d) -> Eigen::Vector2d { return project(SE3::Exp(d) * Ti, Tj, rho); },
        Vec6::Zero());
    const Eigen::Matrix<double, 2, 6> Jj = NumericalJacobian<2, 6>(
        [&](const Vec6& d) -> Eigen::Vector2d { return project(Ti, SE3::Exp(d) * Tj, rho); },
        Vec6::Zero());
    const Eigen::Matrix<double, 2, 1> Jd = NumericalJacobian<2, 1>(
        [&](const Eigen::Matrix<double, 1, 1>& d) -> Eigen::Vector2d {
          return project(Ti, Tj, rho + d[0]);
        },
        Eigen::Matrix<double, 1, 1>::Zero());
    EXPECT_LT((pj.d_pose_i - Ji).norm(), 1e-5 * (1 + Ji.norm())) << pj.d_pose_i << "\n" << Ji;
    EXPECT_LT((-pj.d_pose_i - Jj).norm(), 1e-5 * (1 + Jj.norm()));
    EXPECT_LT((pj.d_rho - Jd).norm(), 1e-5 * (1 + Jd.norm()));
  }
}

TEST(DenseBA, PointsTooCloseOrBehindAreRejected) {
  GridCamera cam{8, 8, 8, 8, 3.5, 3.5};
  // Camera j one unit ahead of i: a point at depth 1 in i is at depth 0 in j.
  const SE3 Ti, Tj(Mat3::Identity(), Vec3(0, 0, 1.0));
  ProjectionJacobians pj;
  EXPECT_FALSE(ProjectGridPixel(cam, Ti, Tj, 3.5, 3.5, 1.0, 0.25, &pj));
  EXPECT_TRUE(ProjectGridPixel(cam, Ti, Tj, 3.5, 3.5, 0.5, 0.25, &pj));  // depth 2 → 1 in j
  EXPECT_NEAR(pj.z, 0.5, 1e-12);
}

TEST(DenseBA, SchurSolveEqualsDenseSolveOfFullSystem) {
  Rng rng = testing::TestRng();
  SyntheticBAProblemOptions o;
  o.num_keyframes = 4;
  o.grid_width = 8;
  o.grid_height = 7;
  SyntheticBAProblem P = MakeSyntheticBAProblem(o, rng);
  Perturb(&P, 1, 0.01, 0.05, rng);
  // Random confidences (different per axis) so every block is exercised; one pixel dropped.
  for (auto& w : P.weights)
    for (auto& x : w) x = Eigen::Vector2f(rng.Uniform(0.1, 1), rng.Uniform(0.1, 1));
  P.weights[0][5].setZero();
  std::vector<float> prior(P.cam.size(), 0.0f);
  for (int p = 0; p < P.cam.size(); p += 2) prior[p] = 1.1f;
  std::vector<BAKeyframe> kfs = P.Keyframes(1);
  kfs[2].inv_depth_prior = prior.data();
  DenseBAOptions opt;
  opt.huber_px = 0.5;
  const DenseBALinearSystem sys = BuildDenseBALinearSystem(P.cam, kfs, P.Edges(), opt);
  ASSERT_EQ(sys.H.rows(), 6 * 3 + 4 * P.cam.size());
  EXPECT_LT((sys.H - sys.H.transpose()).norm(), 1e-9 * sys.H.norm());
  const Eigen::VectorXd dense = sys.H.ldlt().solve(sys.g);
  EXPECT_LT((dense - sys.schur_step).norm(), 1e-7 * dense.norm())
      << "dense " << dense.head(12).transpose() << "\nschur "
      << sys.schur_step.head(12).transpose();
}

// A photometric image of a smooth analytic pattern at `s` working pixels per grid pixel.
PhotometricImage PatternImage(const GridCamera& grid, int s, double phase) {
  PhotometricImage img;
  img.stride = s;
  img.camera = {grid.width * s, grid.height * s,           grid.fx * s,
                grid.fy * s,    (grid.cx + 0.5) * s - 0.5, (grid.cy + 0.5) * s - 0.5};
  const int W = img.camera.width, H = img.camera.height;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      // Low frequency: the analytic gradient then matches the slope of the bilinear interpolant
      // that the cost sees to well under 1%.
      const double a = 0.06 * x + phase, b = 0.05 * y;
      img.value.push_back(static_cast<float>(100 * std::sin(a) * std::cos(b)));
      img.grad_x.push_back(static_cast<float>(100 * 0.06 * std::cos(a) * std::cos(b)));
      img.grad_y.push_back(static_cast<float>(-100 * 0.05 * std::sin(a) * std::sin(b)));
      if (x > 1 && y > 1 && x < W - 2 && y < H - 2 && (x + y) % 3 == 0)
        img.pixels.push_back({float(x), float(y), img.value.back(), (y / s) * grid.width + x / s});
    }
  return img;
}

TEST(DenseBA, GradientOfTheCostMatchesTheLinearSystem) {
  // The right-hand side g must be −½ ∇cost for every term (flow with Huber, photometric, depth and
  // position priors):
  // this checks every Jacobian of the assembled system numerically.
  Rng rng = testing::TestRng();
  SyntheticBAProblemOptions o;
  o.num_keyframes = 3;
  o.grid_width = 6;
  o.grid_height = 5;
  SyntheticBAProblem P = MakeSyntheticBAProblem(o, rng);
  Perturb(&P, 1, 0.01, 0.05, rng);
  for (auto& tg : P.targets)
    for (auto& x : tg) x += Eigen::Vector2f(rng.Normal(0, 0.3), rng.Normal(0, 0.3));
  std::vector<PhotometricImage> photo;
  for (int k = 0; k < 3; ++k) photo.push_back(PatternImage(P.cam, 4, 0.2 * k));
  std::vector<float> prior(P.cam.size(), 0.0f);
  for (int p = 0; p < P.cam.size(); p += 3) prior[p] = 0.6f + 0.1f * static_cast<float>(p % 7);
  DenseBAOptions opt;
  opt.prior_relative_exponent = 2.0;  // weights that differ from pixel to pixel
  opt.huber_px = 0.2;
  opt.photometric_weight = 0.01;
  opt.photometric_huber = 1e3;  // smooth cost for the numerical derivative (Huber: flow term)
  opt.lambda = 0;
  opt.pose_diagonal = 0;
  std::vector<BAKeyframe> kfs = P.Keyframes(1);
  kfs[1].inv_depth_prior = prior.data();
  // Position priors away from the current positions, on a fixed and a free keyframe.
  const Vec3 position0 = P.poses[0].translation() + Vec3(0.01, -0.02, 0.005);
  const Vec3 position2 = P.poses[2].translation() + Vec3(-0.03, 0.01, 0.02);
  kfs[0].position_prior = &position0;
  kfs[0].position_weight = 0.5;
  kfs[2].position_prior = &position2;
  kfs[2].position_weight = 2.0;
  std::vector<BAEdge> edges = P.Edges();
  for (BAEdge& e : edges) {
    e.photo_i = &photo[e.i];
    e.photo_j = &photo[e.j];
  }
  const DenseBALinearSystem sys = BuildDenseBALinearSystem(P.cam, kfs, edges, opt);
  const int n = P.cam.size();
  const int np = 12;
  const double h = 1e-6;
  auto cost = [&]() { return DenseBACost(P.cam, kfs, edges, opt); };
  double max_rel = 0;
  for (int a = 0; a < 2; ++a)  // free poses 1 and 2
    for (int d = 0; d < 6; ++d) {
      const SE3 saved = P.poses[a + 1];
      Vec6 dx = Vec6::Zero();
      dx[d] = h;
      P.poses[a + 1] = SE3::Exp(dx) * saved;
      const double cp = cost();
      P.poses[a + 1] = SE3::Exp(-dx) * saved;
      const double cm = cost();
      P.poses[a + 1] = saved;
      const double num = -0.25 * (cp - cm) / h;
      max_rel = std::max(max_rel, std::abs(num - sys.g[6 * a + d]) / (1e-3 + std::abs(num)));
      EXPECT_NEAR(sys.g[6 * a + d], num, 2e-2 * (1e-3 + std::abs(num))) << "pose " << a << " " << d;
    }
  // Per depth only a few photometric pixels contribute, and the slope of the bilinear interpolant
  // differs locally from the sampled gradient: compare against the block's scale.
  std::vector<std::pair<int, double>> numeric;
  double scale = 0;
  for (int k = 0; k < 3; ++k)
    for (int p = 0; p < n; p += 4) {
      const float saved = P.depths[k][p];
      P.depths[k][p] = saved + 1e-3f;
      const double cp = cost();
      P.depths[k][p] = saved - 1e-3f;
      const double cm = cost();
      P.depths[k][p] = saved;
      numeric.emplace_back(np + k * n + p, -0.25 * (cp - cm) / 1e-3);
      scale = std::max(scale, std::abs(numeric.back().second));
    }
  ASSERT_GT(scale, 0);
  for (const auto& [index, num] : numeric)
    EXPECT_NEAR(sys.g[index], num, 0.02 * scale + 0.02 * std::abs(num)) << "depth " << index;
  (void)max_rel;
}

TEST(DenseBA, RecoversExactPosesAndDepthsFromPerturbedStart) {
  Rng rng = testing::TestRng();
  SyntheticBAProblemOptions o;
  o.num_keyframes = 6;
  SyntheticBAProblem P = MakeSyntheticBAProblem(o, rng);
  // Two fixed poses fix the gauge including the monocular scale.
  Perturb(&P, 2, 0.01, 0.1, rng);
  ASSERT_GT(MaxPoseError(P.poses, P.true_poses), 0.01);
  DenseBAOptions opt;
  opt.iterations = 30;
  opt.lambda = 1e-4;
  opt.pose_diagonal = 1e-6;
  opt.depth_damping = 1e-9;
  opt.adaptive_damping = true;
  std::vector<BAKeyframe> kfs = P.Keyframes(2);
  const DenseBASummary s = RunDenseBA(P.cam, kfs, P.Edges(), opt);
  EXPECT_TRUE(s.solver_ok);
  EXPECT_LT(s.final_cost, 1e-6 * s.initial_cost);
  EXPECT_LT(MaxPoseError(P.poses, P.true_poses), 1e-5);
  EXPECT_LT(MaxDepthError(P.depths, P.true_depths), 1e-4);
}

TEST(DenseBA, FixedDampingConvergesLikeDroid) {
  // DROID's frontend setting (fixed damping, a few iterations) still converges on clean data.
  Rng rng = testing::TestRng();
  SyntheticBAProblem P = MakeSyntheticBAProblem(SyntheticBAProblemOptions(), rng);
  Perturb(&P, 2, 0.003, 0.03, rng);
  DenseBAOptions opt;
  opt.iterations = 12;
  opt.confidence_scale = 1.0;  // confidence 1 everywhere: keep pose_diagonal small relative
  std::vector<BAKeyframe> kfs = P.Keyframes(2);
  const double e0 = MaxPoseError(P.poses, P.true_poses);
  RunDenseBA(P.cam, kfs, P.Edges(), opt);
  EXPECT_LT(MaxPoseError(P.poses, P.true_poses), 0.05 * e0);
  EXPECT_LT(MaxDepthError(P.depths, P.true_depths), 2e-3);
}

TEST(DenseBA, ResultDoesNotDependOnThreading) {
  Rng rng = testing::TestRng();
  SyntheticBAProblem P = MakeSyntheticBAProblem(SyntheticBAProblemOptions(), rng);
  Perturb(&P, 1, 0.01, 0.05, rng);
  SyntheticBAProblem Q = P;
  DenseBAOptions opt;
  opt.iterations = 3;
  std::vector<BAKeyframe> kp = P.Keyframes(1), kq = Q.Keyframes(1);
  opt.parallel = true;
  RunDenseBA(P.cam, kp, P.Edges(), opt);
  opt.parallel = false;
  RunDenseBA(Q.cam, kq, Q.Edges(), opt);
  for (size_t k = 0; k < P.poses.size(); ++k) EXPECT_EQ(P.poses[k].Matrix(), Q.poses[k].Matrix());
  EXPECT_EQ(P.depths, Q.depths);
}

// Only one fixed pose leaves the scale free: the problem starts at half the true scale (inverse
// depth doubled, translations from the first pose halved).
void StartAtHalfScale(SyntheticBAProblem* P) {
  for (size_t k = 1; k < P->poses.size(); ++k)
    P->poses[k].translation() = P->poses[0].translation() + 0.5 * (P->true_poses[k].translation() -
                                                                   P->true_poses[0].translation());
  for (auto& d : P->depths)
    for (float& r : d) r *= 2.0f;
}

// Mean of estimated over true inverse depth over every pixel of every keyframe.
double MeanDepthRatio(const SyntheticBAProblem& P) {
  double ratio = 0;
  int count = 0;
  for (size_t k = 0; k < P.depths.size(); ++k)
    for (size_t p = 0; p < P.depths[k].size(); ++p, ++count)
      ratio += P.depths[k][p] / P.true_depths[k][p];
  return ratio / count;
}

TEST(DenseBA, DepthPriorPullsScaleToThePriors) {
  Rng rng = testing::TestRng();
  SyntheticBAProblemOptions o;
  SyntheticBAProblem P = MakeSyntheticBAProblem(o, rng);
  // From half the true scale, with a depth prior at the true scale.
  StartAtHalfScale(&P);
  std::vector<std::vector<float>> priors = P.true_depths;
  std::vector<BAKeyframe> kfs = P.Keyframes(1);
  for (size_t k = 0; k < kfs.size(); ++k) kfs[k].inv_depth_prior = priors[k].data();
  DenseBAOptions opt;
  opt.iterations = 20;
  opt.adaptive_damping = true;
  RunDenseBA(P.cam, kfs, P.Edges(), opt);
  EXPECT_NEAR(MeanDepthRatio(P), 1.0, 0.01);
  const double path_est = (P.poses.back().translation() - P.poses[0].translation()).norm();
  const double path_true =
      (P.true_poses.back().translation() - P.true_poses[0].translation()).norm();
  EXPECT_NEAR(path_est / path_true, 1.0, 0.01);

  // Without the prior, the scale stays where it started (the flow does not see it).
  SyntheticBAProblem Q = MakeSyntheticBAProblem(o, rng);
  StartAtHalfScale(&Q);
  std::vector<BAKeyframe> kq = Q.Keyframes(1);
  RunDenseBA(Q.cam, kq, Q.Edges(), opt);
  const double path_q = (Q.poses.back().translation() - Q.poses[0].translation()).norm();
  const double path_qt = (Q.true_poses.back().translation() - Q.true_poses[0].translation()).norm();
  EXPECT_NEAR(path_q / path_qt, 0.5, 0.02);
}

TEST(DenseBA, RelativePriorWeighsTheSameDepthErrorAlikeNearAndFar) {
  // One keyframe, no edges: the cost is the prior's alone. Half the pixels near (ρ = 2), half far
  // (ρ = 0.5); each time one half is 10% too deep.
  Rng rng = testing::TestRng();
  SyntheticBAProblemOptions o;
  o.num_keyframes = 2;
  SyntheticBAProblem P = MakeSyntheticBAProblem(o, rng);
  const int n = P.cam.size();
  std::vector<float> prior(n);
  for (int p = 0; p < n; ++p) prior[p] = p % 2 == 0 ? 2.0f : 0.5f;
  auto cost_with_error_on = [&](int parity, double exponent) {
    for (int p = 0; p < n; ++p) P.depths[0][p] = prior[p] / (p % 2 == parity ? 1.1f : 1.0f);
    std::vector<BAKeyframe> kfs = P.Keyframes(1);
    kfs[0].inv_depth_prior = prior.data();
    kfs.resize(1);
    DenseBAOptions opt;
    opt.prior_relative_exponent = exponent;
    return DenseBACost(P.cam, kfs, {}, opt);
  };
  const double near0 = cost_with_error_on(0, 0.0), far0 = cost_with_error_on(1, 0.0);
  EXPECT_NEAR(near0 / far0, 16.0, 1e-3);  // one weight: the error in inverse depth counts
  const double near2 = cost_with_error_on(0, 2.0), far2 = cost_with_error_on(1, 2.0);
  EXPECT_NEAR(near2 / far2, 1.0, 1e-6);  // relative: the same 10% costs the same
  EXPECT_GT(far2, far0);                 // and the far half is held firmer than with one weight
  EXPECT_NEAR(near2, near0, 1e-12);      // at the median (and nearer) the weight stays α
}

TEST(DenseBA, PositionPriorsPullTheScaleToTheirs) {
  // As above, but the scale comes from known camera positions (a robot's) instead of depth
  // priors: the path starts at half its length, the first pose fixed.
  Rng rng = testing::TestRng();
  SyntheticBAProblemOptions o;
  SyntheticBAProblem P = MakeSyntheticBAProblem(o, rng);
  StartAtHalfScale(&P);
  std::vector<Vec3> positions;
  for (const SE3& T : P.true_poses) positions.push_back(T.translation());
  std::vector<BAKeyframe> kfs = P.Keyframes(1);
  for (size_t k = 0; k < kfs.size(); ++k) {
    kfs[k].position_prior = &positions[k];
    kfs[k].position_weight = 1.0;
  }
  DenseBAOptions opt;
  opt.iterations = 20;
  opt.adaptive_damping = true;
  const DenseBASummary s = RunDenseBA(P.cam, kfs, P.Edges(), opt);
  EXPECT_LT(s.final_cost, 1e-6 * s.initial_cost);
  EXPECT_NEAR(MeanDepthRatio(P), 1.0, 0.01);
  for (size_t k = 0; k < P.poses.size(); ++k)
    EXPECT_LT((P.poses[k].translation() - positions[k]).norm(), 1e-3) << "keyframe " << k;
}

TEST(DenseBA, RejectsBadPositionPriors) {
  Rng rng = testing::TestRng();
  SyntheticBAProblem P = MakeSyntheticBAProblem(SyntheticBAProblemOptions(), rng);
  std::vector<BAKeyframe> kfs = P.Keyframes(1);
  const Vec3 nan_position(std::nan(""), 0, 0);
  kfs[1].position_prior = &nan_position;
  kfs[1].position_weight = 1.0;
  EXPECT_THROW(RunDenseBA(P.cam, kfs, P.Edges(), DenseBAOptions()), perseus::Error);
  const Vec3 position = P.poses[1].translation();
  kfs[1].position_prior = &position;
  kfs[1].position_weight = -1.0;
  EXPECT_THROW(RunDenseBA(P.cam, kfs, P.Edges(), DenseBAOptions()), perseus::Error);
}

TEST(DenseBA, RejectsBadEdges) {
  Rng rng = testing::TestRng();
  SyntheticBAProblem P = MakeSyntheticBAProblem(SyntheticBAProblemOptions(), rng);
  std::vector<BAKeyframe> kfs = P.Keyframes(1);
  std::vector<BAEdge> edges = P.Edges();
  edges[0].j = 99;
  EXPECT_THROW(RunDenseBA(P.cam, kfs, edges, DenseBAOptions()), perseus::Error);
}

}  // namespace
}  // namespace perseus::slam

#include "perseus/slam/dense_ba.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <Eigen/Cholesky>

#include "perseus/util/check.h"
#include "perseus/util/statistics.h"
#include "perseus/util/timer.h"

namespace perseus::slam {
namespace {

using Mat26 = Eigen::Matrix<double, 2, 6>;
using MatE = Eigen::Matrix<double, 6, Eigen::Dynamic>;

// Huber IRLS factor for one residual axis, and its cost (equal to r² inside the threshold).
inline double HuberWeight(double r, double k) {
  if (k <= 0) return 1.0;
  const double a = std::abs(r);
  return a <= k ? 1.0 : k / a;
}
inline double HuberCost(double r, double k) {
  const double a = std::abs(r);
  if (k <= 0 || a <= k) return r * r;
  return 2.0 * k * a - k * k;
}

// The linearisation of one edge: per pixel E(p) = J_i(p)ᵀ W J_rho(p), c(p) = J_rhoᵀ W J_rho,
// b(p) = J_rhoᵀ W r; per edge A = Σ J_iᵀ W J_i and g = Σ J_iᵀ W r (J_j = −J_i).
struct EdgeLinearization {
  MatE E;
  Eigen::VectorXd c;
  Eigen::VectorXd b;
  Mat6 A;
  Vec6 g;
  double cost = 0;
  int valid = 0;
};

// Per-edge constants: the relative pose and its pieces in the frame of camera j.
struct EdgeGeometry {
  Mat3 R;    // rotation of cam_j_from_cam_i
  Vec3 t;    // translation of cam_j_from_cam_i
  Vec3 s;    // R_jᵀ t_j (world_from_cam_j = [R_j, t_j])
  Mat3 Rjt;  // R_jᵀ
};

EdgeGeometry MakeEdgeGeometry(const SE3& world_from_cam_i, const SE3& world_from_cam_j) {
  EdgeGeometry g;
  const SE3 j_from_i = world_from_cam_j.Inverse() * world_from_cam_i;
  g.R = j_from_i.rotation_matrix();
  g.t = j_from_i.translation();
  g.Rjt = world_from_cam_j.rotation_matrix().transpose();
  g.s = g.Rjt * world_from_cam_j.translation();
  return g;
}

// Projection of one pixel and its Jacobians, with the pose Jacobian expressed in the standard
// form J' such that d(pi)/d(delta_i) = J' · blockdiag(R_jᵀ, R_jᵀ).
inline bool ProjectPixel(const GridCamera& cam, const EdgeGeometry& eg, double u, double v,
                         double rho, double min_ratio, Eigen::Vector2d* pi, Mat26* Jp,
                         Eigen::Vector2d* Jd) {
  const Vec3 pbar((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
  const Vec3 X = eg.R * pbar + rho * eg.t;
  if (!(X.z() >= min_ratio)) return false;
  const double iz = 1.0 / X.z();
  const double x = X.x() * iz, y = X.y() * iz;
  (*pi) << cam.fx * x + cam.cx, cam.fy * y + cam.cy;
  if (Jp == nullptr) return true;
  // d(pi)/dX rows a = (a0, 0, a2), b = (0, b1, b2).
  const double a0 = cam.fx * iz, a2 = -cam.fx * x * iz;
  const double b1 = cam.fy * iz, b2 = -cam.fy * y * iz;
  // dX/d(delta) (in camera j's rotated frame) = [rho I, -hat(q)], q = X + rho s.
  const Vec3 q = X + rho * eg.s;
  (*Jp) << rho * a0, 0.0, rho * a2, a2 * q.y(), a0 * q.z() - a2 * q.x(), -a0 * q.y(),  //
      0.0, rho * b1, rho * b2, -b1 * q.z() + b2 * q.y(), -b2 * q.x(), b1 * q.x();
  (*Jd) << a0 * eg.t.x() + a2 * eg.t.z(), b1 * eg.t.y() + b2 * eg.t.z();
  return true;
}

// Bilinear sample of a row-major float image; false outside [0, w−1] × [0, h−1].
inline bool Sample(const std::vector<float>& img, int w, int h, double x, double y, double* out) {
  if (!(x >= 0 && y >= 0 && x <= w - 1.001 && y <= h - 1.001)) return false;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0;
  const float* r0 = img.data() + y0 * w + x0;
  const float* r1 = r0 + w;
  *out = (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
  return true;
}

// The photometric residuals of one edge, accumulated into the same blocks as the flow residuals
// (each pixel uses its grid cell's inverse depth, so the depth block stays diagonal).
void AddPhotometric(const GridCamera& grid, const EdgeGeometry& eg, const PhotometricImage& pi_img,
                    const PhotometricImage& pj_img, const float* rho, const DenseBAOptions& opt,
                    EdgeLinearization* lin, Mat6* A, Vec6* g, double* cost, int* valid) {
  (void)grid;
  const GridCamera& wc = pj_img.camera;
  const int W = wc.width, H = wc.height;
  const double w0 = opt.confidence_scale * opt.photometric_weight;
  Eigen::Vector2d pi, Jd;
  Mat26 Jp;
  for (const PhotometricImage::Pixel& px : pi_img.pixels) {
    const double r_cell = rho[px.cell];
    if (!std::isfinite(r_cell)) continue;
    if (!ProjectPixel(pi_img.camera, eg, px.x, px.y, r_cell, opt.min_point_depth_ratio, &pi, &Jp,
                      &Jd))
      continue;
    double vj, gx, gy;
    if (!Sample(pj_img.value, W, H, pi.x(), pi.y(), &vj)) continue;
    Sample(pj_img.grad_x, W, H, pi.x(), pi.y(), &gx);
    Sample(pj_img.grad_y, W, H, pi.x(), pi.y(), &gy);
    const double r = px.value - vj;
    const double w = w0 * HuberWeight(r, opt.photometric_huber);
    *cost += w0 * HuberCost(r, opt.photometric_huber);
    ++*valid;
    const Vec6 j = gx * Jp.row(0).transpose() + gy * Jp.row(1).transpose();
    const double jd = gx * Jd.x() + gy * Jd.y();
    A->noalias() += w * j * j.transpose();
    g->noalias() += (w * r) * j;
    lin->E.col(px.cell).noalias() += (w * jd) * j;
    lin->c[px.cell] += w * jd * jd;
    lin->b[px.cell] += w * jd * r;
  }
}

double PhotometricCost(const EdgeGeometry& eg, const PhotometricImage& pi_img,
                       const PhotometricImage& pj_img, const float* rho, const DenseBAOptions& opt,
                       int* valid) {
  const GridCamera& wc = pj_img.camera;
  const double w0 = opt.confidence_scale * opt.photometric_weight;
  double cost = 0;
  Eigen::Vector2d pi;
  for (const PhotometricImage::Pixel& px : pi_img.pixels) {
    const double r_cell = rho[px.cell];
    double vj;
    if (!std::isfinite(r_cell) ||
        !ProjectPixel(pi_img.camera, eg, px.x, px.y, r_cell, opt.min_point_depth_ratio, &pi,
                      nullptr, nullptr) ||
        !Sample(pj_img.value, wc.width, wc.height, pi.x(), pi.y(), &vj))
      continue;
    cost += w0 * HuberCost(px.value - vj, opt.photometric_huber);
    ++*valid;
  }
  return cost;
}

void LinearizeEdge(const GridCamera& cam, const std::vector<BAKeyframe>& kfs, const BAEdge& edge,
                   const DenseBAOptions& opt, EdgeLinearization* lin) {
  const int n = cam.size();
  const EdgeGeometry eg =
      MakeEdgeGeometry(*kfs[edge.i].world_from_cam, *kfs[edge.j].world_from_cam);
  const float* rho = kfs[edge.i].inv_depth;
  lin->E.setZero(6, n);
  lin->c.setZero(n);
  lin->b.setZero(n);
  Mat6 A = Mat6::Zero();
  Vec6 g = Vec6::Zero();
  double cost = 0;
  int valid = 0;
  Eigen::Vector2d pi, Jd;
  Mat26 Jp;
  const int rows = edge.target != nullptr ? cam.height : 0;
  for (int v = 0, p = 0; v < rows; ++v) {
    for (int u = 0; u < cam.width; ++u, ++p) {
      const Eigen::Vector2f& tw = edge.weight[p];
      const Eigen::Vector2f& tg = edge.target[p];
      if (!(tw.x() > 0 || tw.y() > 0) || !std::isfinite(tg.x()) || !std::isfinite(tg.y()) ||
          !std::isfinite(rho[p]))
        continue;
      if (!ProjectPixel(cam, eg, u, v, rho[p], opt.min_point_depth_ratio, &pi, &Jp, &Jd)) continue;
      const double rx = tg.x() - pi.x(), ry = tg.y() - pi.y();
      const double wx0 = opt.confidence_scale * std::max(0.0f, tw.x());
      const double wy0 = opt.confidence_scale * std::max(0.0f, tw.y());
      const double wx = wx0 * HuberWeight(rx, opt.huber_px);
      const double wy = wy0 * HuberWeight(ry, opt.huber_px);
      cost += wx0 * HuberCost(rx, opt.huber_px) + wy0 * HuberCost(ry, opt.huber_px);
      ++valid;
      const auto jx = Jp.row(0).transpose();
      const auto jy = Jp.row(1).transpose();
      A.noalias() += wx * jx * jx.transpose() + wy * jy * jy.transpose();
      g.noalias() += (wx * rx) * jx + (wy * ry) * jy;
      lin->E.col(p).noalias() = (wx * Jd.x()) * jx + (wy * Jd.y()) * jy;
      lin->c[p] = wx * Jd.x() * Jd.x() + wy * Jd.y() * Jd.y();
      lin->b[p] = wx * Jd.x() * rx + wy * Jd.y() * ry;
    }
  }
  if (edge.photo_i != nullptr && edge.photo_j != nullptr)
    AddPhotometric(cam, eg, *edge.photo_i, *edge.photo_j, rho, opt, lin, &A, &g, &cost, &valid);
  // Back from the standard form to left perturbations of world_from_cam_i: J = J' D,
  // D = blockdiag(R_jᵀ, R_jᵀ).
  Mat6 D = Mat6::Zero();
  D.topLeftCorner<3, 3>() = eg.Rjt;
  D.bottomRightCorner<3, 3>() = eg.Rjt;
  lin->A = D.transpose() * A * D;
  lin->g = D.transpose() * g;
  lin->E = D.transpose() * lin->E;
  lin->cost = cost;
  lin->valid = valid;
}

template <typename F>
void ForEach(int n, bool parallel, const F& f) {
  if (parallel && n > 1) {
    tbb::parallel_for(tbb::blocked_range<int>(0, n, 1), [&](const tbb::blocked_range<int>& r) {
      for (int k = r.begin(); k != r.end(); ++k) f(k);
    });
  } else {
    for (int k = 0; k < n; ++k) f(k);
  }
}

void CheckInputs(const GridCamera& cam, const std::vector<BAKeyframe>& kfs,
                 const std::vector<BAEdge>& edges, const DenseBAOptions& opt) {
  PERSEUS_CHECK(cam.Check(), "dense BA: invalid grid camera");
  PERSEUS_CHECK(opt.Check(), "dense BA: invalid options");
  for (const BAKeyframe& kf : kfs)
    PERSEUS_CHECK(kf.world_from_cam != nullptr && kf.inv_depth != nullptr,
                  "dense BA: keyframe without pose or depth");
  for (const BAKeyframe& kf : kfs)
    PERSEUS_CHECK(
        kf.position_prior == nullptr || (std::isfinite(kf.position_weight) &&
                                         kf.position_weight >= 0 && kf.position_prior->allFinite()),
        "dense BA: a position prior with a non-finite value or a negative weight");
  const int n = static_cast<int>(kfs.size());
  for (const BAEdge& e : edges) {
    PERSEUS_CHECK(e.i >= 0 && e.i < n && e.j >= 0 && e.j < n && e.i != e.j,
                  "dense BA: edge {}->{} out of range (n = {})", e.i, e.j, n);
    PERSEUS_CHECK((e.target != nullptr && e.weight != nullptr) ||
                      (e.photo_i != nullptr && e.photo_j != nullptr),
                  "dense BA: edge without data");
  }
}

// Everything one Gauss–Newton step needs, built from the current state.
struct Linearization {
  std::vector<EdgeLinearization> edges;
  std::vector<int> pose_index;  // keyframe -> free pose slot or -1
  std::vector<bool> fixed_depth;
  int num_free = 0;
  std::vector<std::vector<int>> edges_from;  // keyframe -> edges with that source
  std::vector<Eigen::VectorXd> C, b;         // damped depth diagonal and rhs per keyframe
  Eigen::MatrixXd B;                         // damped pose block (6 num_free square)
  Eigen::VectorXd gp;                        // pose rhs
  double cost = 0;
  int valid = 0;
};

// The median of each keyframe's prior inverse depth, which the prior's per-pixel weight refers to
// (DenseBAOptions::prior_relative_exponent); 0 for a keyframe without a prior, and for every
// keyframe when the weight is one for all pixels. The priors do not change during a BA call, so
// it computes these once.
std::vector<double> PriorMedians(const GridCamera& cam, const std::vector<BAKeyframe>& kfs,
                                 const DenseBAOptions& opt) {
  std::vector<double> medians(kfs.size(), 0.0);
  if (opt.prior_relative_exponent == 0) return medians;
  for (size_t k = 0; k < kfs.size(); ++k) {
    const float* prior = kfs[k].inv_depth_prior;
    if (prior == nullptr) continue;
    std::vector<float> positive;
    for (int p = 0; p < cam.size(); ++p)
      if (prior[p] > 0) positive.push_back(prior[p]);
    medians[k] = Median(std::move(positive));  // 0 without any
  }
  return medians;
}

// The prior term's weight α w at a pixel with prior inverse depth `prior` > 0 of a keyframe whose
// prior has the given median.
double PriorWeight(double median, float prior, const DenseBAOptions& opt) {
  if (median <= 0) return opt.prior_weight;
  const double r = median / prior;
  const double f =
      opt.prior_relative_exponent == 2.0 ? r * r : std::pow(r, opt.prior_relative_exponent);
  return opt.prior_weight * std::clamp(f, 1.0, 16.0);
}

double PriorCost(const GridCamera& cam, const std::vector<BAKeyframe>& kfs,
                 const DenseBAOptions& opt, const std::vector<double>& medians) {
  double cost = 0;
  for (size_t k = 0; k < kfs.size(); ++k) {
    const float* prior = kfs[k].inv_depth_prior;
    if (prior == nullptr) continue;
    for (int p = 0; p < cam.size(); ++p) {
      if (!(prior[p] > 0)) continue;
      const double r = double(kfs[k].inv_depth[p]) - prior[p];
      cost += PriorWeight(medians[k], prior[p], opt) * r * r;
    }
  }
  return cost;
}

// β ‖t − t_prior‖² over the keyframes with a position prior (fixed ones too: their cost is
// constant, but part of the state's).
double PositionCost(const std::vector<BAKeyframe>& kfs) {
  double cost = 0;
  for (const BAKeyframe& kf : kfs)
    if (kf.position_prior != nullptr && kf.position_weight > 0)
      cost += kf.position_weight *
              (kf.world_from_cam->translation() - *kf.position_prior).squaredNorm();
  return cost;
}

void Linearize(const GridCamera& cam, const std::vector<BAKeyframe>& kfs,
               const std::vector<BAEdge>& edges, const DenseBAOptions& opt,
               const std::vector<double>& prior_medians, double lambda, Linearization* L) {
  const int nk = static_cast<int>(kfs.size());
  const int ne = static_cast<int>(edges.size());
  const int n = cam.size();
  L->edges.resize(ne);
  ForEach(ne, opt.parallel, [&](int e) { LinearizeEdge(cam, kfs, edges[e], opt, &L->edges[e]); });

  L->pose_index.assign(nk, -1);
  L->num_free = 0;
  for (int k = 0; k < nk; ++k)
    if (!kfs[k].fixed) L->pose_index[k] = L->num_free++;
  L->edges_from.assign(nk, {});
  L->fixed_depth.resize(nk);
  for (int k = 0; k < nk; ++k) L->fixed_depth[k] = kfs[k].fixed_depth;
  for (int e = 0; e < ne; ++e) L->edges_from[edges[e].i].push_back(e);

  const int np = 6 * L->num_free;
  L->B.setZero(np, np);
  L->gp.setZero(np);
  L->cost = 0;
  L->valid = 0;
  for (int e = 0; e < ne; ++e) {
    const EdgeLinearization& el = L->edges[e];
    const int a = L->pose_index[edges[e].i], b = L->pose_index[edges[e].j];
    if (a >= 0) {
      L->B.block<6, 6>(6 * a, 6 * a) += el.A;
      L->gp.segment<6>(6 * a) += el.g;
    }
    if (b >= 0) {
      L->B.block<6, 6>(6 * b, 6 * b) += el.A;
      L->gp.segment<6>(6 * b) -= el.g;
    }
    if (a >= 0 && b >= 0) {
      L->B.block<6, 6>(6 * a, 6 * b) -= el.A;
      L->B.block<6, 6>(6 * b, 6 * a) -= el.A;
    }
    L->cost += el.cost;
    L->valid += el.valid;
  }
  // Position priors: with T' = Exp(δ) T the translation moves by d t / d δ = [I, −hat(t)].
  for (int k = 0; k < nk; ++k) {
    const BAKeyframe& kf = kfs[k];
    const int a = L->pose_index[k];
    if (a < 0 || kf.position_prior == nullptr || kf.position_weight <= 0) continue;
    const Mat36 J = kf.world_from_cam->ActionJacobianPose(Vec3::Zero());
    const Vec3 r = *kf.position_prior - kf.world_from_cam->translation();
    L->B.block<6, 6>(6 * a, 6 * a) += kf.position_weight * J.transpose() * J;
    L->gp.segment<6>(6 * a) += kf.position_weight * J.transpose() * r;
  }
  L->cost += PositionCost(kfs);
  for (int r = 0; r < np; ++r) L->B(r, r) += opt.pose_diagonal + lambda * L->B(r, r);

  L->C.resize(nk);
  L->b.resize(nk);
  for (int k = 0; k < nk; ++k) {
    Eigen::VectorXd& C = L->C[k];
    Eigen::VectorXd& b = L->b[k];
    C.setZero(n);
    b.setZero(n);
    for (int e : L->edges_from[k]) {
      C += L->edges[e].c;
      b += L->edges[e].b;
    }
    C *= 1.0 + lambda;
    const float* prior = kfs[k].inv_depth_prior;
    for (int p = 0; p < n; ++p) {
      if (prior != nullptr && prior[p] > 0) {
        const double wp = PriorWeight(prior_medians[k], prior[p], opt);
        const double r = double(prior[p]) - kfs[k].inv_depth[p];
        C[p] += wp;
        b[p] += wp * r;
        L->cost += wp * r * r;  // the prior's cost (PriorCost), from the same weights
      } else {
        C[p] += opt.depth_damping;
      }
    }
  }
}

// The rows of the pose–depth block for the depths of keyframe k: (pose slot, 6×n block).
void StackPoseDepthRows(const Linearization& L, const std::vector<BAEdge>& edges, int k, int n,
                        Eigen::MatrixXd* M, std::vector<int>* slots) {
  slots->clear();
  std::vector<std::pair<int, int>> rows;  // (slot, edge or -1 for the source pose)
  if (L.pose_index[k] >= 0) rows.emplace_back(L.pose_index[k], -1);
  for (int e : L.edges_from[k])
    if (L.pose_index[edges[e].j] >= 0) rows.emplace_back(L.pose_index[edges[e].j], e);
  M->setZero(6 * rows.size(), n);
  for (size_t r = 0; r < rows.size(); ++r) {
    slots->push_back(rows[r].first);
    auto block = M->middleRows<6>(6 * r);
    if (rows[r].second < 0) {
      for (int e : L.edges_from[k]) block += L.edges[e].E;
    } else {
      block = -L.edges[rows[r].second].E;
    }
  }
}

// Solves the damped system by the Schur complement; returns false if it is not positive
// definite. dx: 6 num_free pose steps; dd: per-keyframe depth steps.
bool SolveSchur(const GridCamera& cam, const std::vector<BAEdge>& edges, const Linearization& L,
                bool parallel, Eigen::VectorXd* dx, std::vector<Eigen::VectorXd>* dd,
                DenseBASummary* summary) {
  const int nk = static_cast<int>(L.C.size());
  const int n = cam.size();
  const int np = 6 * L.num_free;
  Stopwatch watch;
  // Per source keyframe: M diag(1/C) Mᵀ and M (b/C), computed in parallel, summed in order.
  std::vector<Eigen::MatrixXd> M(nk), P(nk);
  std::vector<Eigen::VectorXd> q(nk);
  std::vector<std::vector<int>> slots(nk);
  ForEach(nk, parallel, [&](int k) {
    if (L.fixed_depth[k]) return;  // constant depths: no coupling, no step
    StackPoseDepthRows(L, edges, k, n, &M[k], &slots[k]);
    if (M[k].rows() == 0) return;
    // P = M C⁻¹ Mᵀ as a symmetric rank update (half the work of a general product).
    const Eigen::VectorXd inv_c = L.C[k].cwiseInverse();
    const Eigen::MatrixXd Ms = M[k] * inv_c.cwiseSqrt().asDiagonal();
    P[k].setZero(M[k].rows(), M[k].rows());
    P[k].selfadjointView<Eigen::Lower>().rankUpdate(Ms);
    P[k].triangularView<Eigen::StrictlyUpper>() = P[k].transpose();
    q[k].noalias() = M[k] * L.b[k].cwiseProduct(inv_c);
  });
  Eigen::MatrixXd S = L.B;
  Eigen::VectorXd rhs = L.gp;
  for (int k = 0; k < nk; ++k) {
    const std::vector<int>& s = slots[k];
    for (size_t a = 0; a < s.size(); ++a) {
      rhs.segment<6>(6 * s[a]) -= q[k].segment<6>(6 * a);
      for (size_t b = 0; b < s.size(); ++b)
        S.block<6, 6>(6 * s[a], 6 * s[b]) -= P[k].block<6, 6>(6 * a, 6 * b);
    }
  }
  summary->schur_ms += watch.ElapsedMs();
  watch.Restart();
  dx->setZero(np);
  bool ok = true;
  if (np > 0) {
    Eigen::LDLT<Eigen::MatrixXd> ldlt(S);
    ok = ldlt.info() == Eigen::Success && ldlt.isPositive();
    if (ok) {
      *dx = ldlt.solve(rhs);
      ok = dx->allFinite();
    }
    if (!ok) dx->setZero(np);
  }
  // Back-substitution: dd = C⁻¹ (b − Mᵀ dx).
  dd->resize(nk);
  for (int k = 0; k < nk; ++k) {
    Eigen::VectorXd r = L.b[k];
    const std::vector<int>& s = slots[k];
    if (ok) {
      Eigen::VectorXd xs(6 * s.size());
      for (size_t a = 0; a < s.size(); ++a) xs.segment<6>(6 * a) = dx->segment<6>(6 * s[a]);
      if (!s.empty()) r.noalias() -= M[k].transpose() * xs;
    }
    (*dd)[k] =
        L.fixed_depth[k] ? Eigen::VectorXd::Zero(n) : Eigen::VectorXd(r.cwiseQuotient(L.C[k]));
  }
  summary->solve_ms += watch.ElapsedMs();
  return ok;
}

struct State {
  std::vector<SE3> poses;
  std::vector<std::vector<float>> depths;
};

State Save(const GridCamera& cam, const std::vector<BAKeyframe>& kfs) {
  State s;
  for (const BAKeyframe& kf : kfs) {
    s.poses.push_back(*kf.world_from_cam);
    s.depths.emplace_back(kf.inv_depth, kf.inv_depth + cam.size());
  }
  return s;
}

void Restore(const State& s, const std::vector<BAKeyframe>& kfs) {
  for (size_t k = 0; k < kfs.size(); ++k) {
    *kfs[k].world_from_cam = s.poses[k];
    std::copy(s.depths[k].begin(), s.depths[k].end(), kfs[k].inv_depth);
  }
}

void Apply(const GridCamera& cam, const Linearization& L, const Eigen::VectorXd& dx,
           const std::vector<Eigen::VectorXd>& dd, const DenseBAOptions& opt,
           const std::vector<BAKeyframe>& kfs) {
  for (size_t k = 0; k < kfs.size(); ++k) {
    const int a = L.pose_index[k];
    if (a >= 0) *kfs[k].world_from_cam = SE3::Exp(dx.segment<6>(6 * a)) * *kfs[k].world_from_cam;
    float* rho = kfs[k].inv_depth;
    for (int p = 0; p < cam.size(); ++p) {
      const double r = rho[p] + dd[k][p];
      rho[p] = static_cast<float>(std::isfinite(r) ? std::max(r, opt.min_inverse_depth)
                                                   : opt.min_inverse_depth);
    }
  }
}

}  // namespace

GridCamera GridCamera::FromInput(int input_width, int input_height, double fx, double fy, double cx,
                                 double cy, int stride) {
  PERSEUS_CHECK(stride > 0 && input_width % stride == 0 && input_height % stride == 0,
                "grid: input {}x{} is not a multiple of stride {}", input_width, input_height,
                stride);
  GridCamera g;
  g.width = input_width / stride;
  g.height = input_height / stride;
  g.fx = fx / stride;
  g.fy = fy / stride;
  g.cx = (cx + 0.5) / stride - 0.5;
  g.cy = (cy + 0.5) / stride - 0.5;
  return g;
}

bool DenseBAOptions::Check() const {
  return iterations >= 0 && lambda >= 0 && pose_diagonal >= 0 && depth_damping > 0 &&
         confidence_scale > 0 && min_point_depth_ratio > 0 && min_inverse_depth > 0 &&
         prior_weight >= 0 && std::isfinite(prior_relative_exponent) && huber_px >= 0 &&
         photometric_weight >= 0 && photometric_huber > 0;
}

bool ProjectGridPixel(const GridCamera& cam, const SE3& world_from_cam_i,
                      const SE3& world_from_cam_j, double u, double v, double rho, double min_ratio,
                      ProjectionJacobians* out) {
  const EdgeGeometry eg = MakeEdgeGeometry(world_from_cam_i, world_from_cam_j);
  Mat26 Jp;
  Eigen::Vector2d Jd;
  if (!ProjectPixel(cam, eg, u, v, rho, min_ratio, &out->pi, &Jp, &Jd)) return false;
  Mat6 D = Mat6::Zero();
  D.topLeftCorner<3, 3>() = eg.Rjt;
  D.bottomRightCorner<3, 3>() = eg.Rjt;
  out->d_pose_i = Jp * D;
  out->d_rho = Jd;
  out->z = (eg.R * Vec3((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0) + rho * eg.t).z();
  return true;
}

namespace {

double CostWithPriorMedians(const GridCamera& cam, const std::vector<BAKeyframe>& kfs,
                            const std::vector<BAEdge>& edges, const DenseBAOptions& opt,
                            const std::vector<double>& prior_medians, int* valid_residuals) {
  std::vector<double> costs(edges.size(), 0.0);
  std::vector<int> valid(edges.size(), 0);
  ForEach(static_cast<int>(edges.size()), opt.parallel, [&](int e) {
    const BAEdge& edge = edges[e];
    const EdgeGeometry eg =
        MakeEdgeGeometry(*kfs[edge.i].world_from_cam, *kfs[edge.j].world_from_cam);
    const float* rho = kfs[edge.i].inv_depth;
    Eigen::Vector2d pi;
    if (edge.photo_i != nullptr && edge.photo_j != nullptr)
      costs[e] += PhotometricCost(eg, *edge.photo_i, *edge.photo_j, rho, opt, &valid[e]);
    const int rows = edge.target != nullptr ? cam.height : 0;
    for (int v = 0, p = 0; v < rows; ++v) {
      for (int u = 0; u < cam.width; ++u, ++p) {
        const Eigen::Vector2f& tw = edge.weight[p];
        const Eigen::Vector2f& tg = edge.target[p];
        if (!(tw.x() > 0 || tw.y() > 0) || !std::isfinite(tg.x()) || !std::isfinite(tg.y()) ||
            !std::isfinite(rho[p]))
          continue;
        if (!ProjectPixel(cam, eg, u, v, rho[p], opt.min_point_depth_ratio, &pi, nullptr, nullptr))
          continue;
        costs[e] += opt.confidence_scale *
                    (std::max(0.0f, tw.x()) * HuberCost(tg.x() - pi.x(), opt.huber_px) +
                     std::max(0.0f, tw.y()) * HuberCost(tg.y() - pi.y(), opt.huber_px));
        ++valid[e];
      }
    }
  });
  double cost = PriorCost(cam, kfs, opt, prior_medians) + PositionCost(kfs);
  int nvalid = 0;
  for (size_t e = 0; e < edges.size(); ++e) {
    cost += costs[e];
    nvalid += valid[e];
  }
  if (valid_residuals != nullptr) *valid_residuals = nvalid;
  return cost;
}

}  // namespace

double DenseBACost(const GridCamera& cam, const std::vector<BAKeyframe>& kfs,
                   const std::vector<BAEdge>& edges, const DenseBAOptions& opt,
                   int* valid_residuals) {
  CheckInputs(cam, kfs, edges, opt);
  return CostWithPriorMedians(cam, kfs, edges, opt, PriorMedians(cam, kfs, opt), valid_residuals);
}

DenseBASummary RunDenseBA(const GridCamera& cam, const std::vector<BAKeyframe>& kfs,
                          const std::vector<BAEdge>& edges, const DenseBAOptions& opt) {
  CheckInputs(cam, kfs, edges, opt);
  DenseBASummary summary;
  summary.total_residuals = static_cast<int>(edges.size()) * cam.size();
  double lambda = opt.lambda;
  Linearization L;
  Eigen::VectorXd dx;
  std::vector<Eigen::VectorXd> dd;
  bool have_cost = false;
  const std::vector<double> prior_medians = PriorMedians(cam, kfs, opt);
  for (int it = 0; it < opt.iterations; ++it) {
    Stopwatch watch;
    Linearize(cam, kfs, edges, opt, prior_medians, lambda, &L);
    summary.linearize_ms += watch.ElapsedMs();
    if (!have_cost) {
      summary.initial_cost = L.cost;
      have_cost = true;
    }
    summary.final_cost = L.cost;
    summary.valid_residuals = L.valid;
    const bool ok = SolveSchur(cam, edges, L, opt.parallel, &dx, &dd, &summary);
    summary.solver_ok = summary.solver_ok && ok;
    ++summary.iterations;
    if (!opt.adaptive_damping) {
      Apply(cam, L, dx, dd, opt, kfs);
      continue;
    }
    const State before = Save(cam, kfs);
    Apply(cam, L, dx, dd, opt, kfs);
    int valid = 0;
    const double cost = CostWithPriorMedians(cam, kfs, edges, opt, prior_medians, &valid);
    if (ok && cost <= L.cost) {
      summary.final_cost = cost;
      summary.valid_residuals = valid;
      lambda = std::max(lambda / 10.0, 1e-12);
    } else {
      Restore(before, kfs);
      lambda = std::max(lambda * 10.0, 1e-6);
    }
  }
  if (!opt.adaptive_damping && summary.iterations > 0)
    summary.final_cost =
        CostWithPriorMedians(cam, kfs, edges, opt, prior_medians, &summary.valid_residuals);
  return summary;
}

DenseBALinearSystem BuildDenseBALinearSystem(const GridCamera& cam,
                                             const std::vector<BAKeyframe>& kfs,
                                             const std::vector<BAEdge>& edges,
                                             const DenseBAOptions& opt) {
  CheckInputs(cam, kfs, edges, opt);
  Linearization L;
  Linearize(cam, kfs, edges, opt, PriorMedians(cam, kfs, opt), opt.lambda, &L);
  const int nk = static_cast<int>(kfs.size());
  const int n = cam.size();
  const int np = 6 * L.num_free;
  const int nd = nk * n;
  DenseBALinearSystem sys;
  sys.H.setZero(np + nd, np + nd);
  sys.g.setZero(np + nd);
  sys.H.topLeftCorner(np, np) = L.B;
  sys.g.head(np) = L.gp;
  for (int k = 0; k < nk; ++k) {
    for (int p = 0; p < n; ++p) {
      sys.H(np + k * n + p, np + k * n + p) = L.C[k][p];
      sys.g[np + k * n + p] = L.b[k][p];
    }
  }
  for (size_t e = 0; e < edges.size(); ++e) {
    const int src = edges[e].i;
    const int a = L.pose_index[src], b = L.pose_index[edges[e].j];
    for (int p = 0; p < n; ++p) {
      const int d = np + src * n + p;
      const Vec6 E = L.edges[e].E.col(p);
      if (a >= 0) {
        sys.H.block<6, 1>(6 * a, d) += E;
        sys.H.block<1, 6>(d, 6 * a) += E.transpose();
      }
      if (b >= 0) {
        sys.H.block<6, 1>(6 * b, d) -= E;
        sys.H.block<1, 6>(d, 6 * b) -= E.transpose();
      }
    }
  }
  Eigen::VectorXd dx;
  std::vector<Eigen::VectorXd> dd;
  DenseBASummary summary;
  SolveSchur(cam, edges, L, false, &dx, &dd, &summary);
  sys.schur_step.resize(np + nd);
  sys.schur_step.head(np) = dx;
  for (int k = 0; k < nk; ++k) sys.schur_step.segment(np + k * n, n) = dd[k];
  return sys;
}

}  // namespace perseus::slam

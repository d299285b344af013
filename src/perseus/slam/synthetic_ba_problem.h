// A synthetic dense-BA problem with exact ground truth, for tests and benchmarks: keyframes on a
// smooth forward-and-sideways path, random smooth inverse-depth maps around 1, and noise-free
// correspondences for every edge (the true projections, confidence 1).
#pragma once

#include <cmath>
#include <vector>

#include "perseus/geometry/se3.h"
#include "perseus/geometry/so3.h"
#include "perseus/slam/dense_ba.h"
#include "perseus/util/random.h"

namespace perseus::slam {

struct SyntheticBAProblemOptions {
  int num_keyframes = 6;
  int grid_width = 12, grid_height = 12;
  double focal = 12.0;         // grid pixels (a 90° field of view at grid 24)
  double step_forward = 0.05;  // per keyframe, in units of the mean depth
  double step_sideways = 0.02;
  double rotation_step_rad = 0.01;
  int max_edge_gap = 3;  // edges i→j for all 0 < |i − j| ≤ this
};

struct SyntheticBAProblem {
  GridCamera cam;
  std::vector<SE3> true_poses;
  std::vector<std::vector<float>> true_depths;
  std::vector<SE3> poses;  // current estimate (starts at the truth)
  std::vector<std::vector<float>> depths;
  std::vector<int> edge_i, edge_j;
  std::vector<std::vector<Eigen::Vector2f>> targets, weights;

  std::vector<BAKeyframe> Keyframes(int num_fixed) {
    std::vector<BAKeyframe> kfs(poses.size());
    for (size_t k = 0; k < poses.size(); ++k) {
      kfs[k].world_from_cam = &poses[k];
      kfs[k].inv_depth = depths[k].data();
      kfs[k].fixed = static_cast<int>(k) < num_fixed;
    }
    return kfs;
  }
  std::vector<BAEdge> Edges() const {
    std::vector<BAEdge> edges(edge_i.size());
    for (size_t e = 0; e < edges.size(); ++e)
      edges[e] = {edge_i[e], edge_j[e], targets[e].data(), weights[e].data()};
    return edges;
  }
};

inline SyntheticBAProblem MakeSyntheticBAProblem(const SyntheticBAProblemOptions& o, Rng& rng) {
  SyntheticBAProblem P;
  P.cam.width = o.grid_width;
  P.cam.height = o.grid_height;
  P.cam.fx = P.cam.fy = o.focal;
  P.cam.cx = (o.grid_width - 1) / 2.0;
  P.cam.cy = (o.grid_height - 1) / 2.0;
  const int n = P.cam.size();
  for (int k = 0; k < o.num_keyframes; ++k) {
    const Vec3 t(o.step_sideways * k + 0.005 * std::sin(1.3 * k),
                 0.3 * o.step_sideways * std::sin(0.7 * k), o.step_forward * k);
    const Vec3 phi(o.rotation_step_rad * std::sin(0.9 * k), o.rotation_step_rad * k * 0.5,
                   0.5 * o.rotation_step_rad * k);
    P.true_poses.push_back(SE3(so3::Exp(phi), t));
    // A smooth random inverse-depth map around 1 (depth 0.7..1.5).
    const double a = rng.Uniform(-0.2, 0.2), b = rng.Uniform(-0.2, 0.2);
    const double f1 = rng.Uniform(0.5, 2.0), f2 = rng.Uniform(0.5, 2.0), ph = rng.Uniform(0, 6);
    std::vector<float> rho(n);
    for (int v = 0, p = 0; v < P.cam.height; ++v) {
      for (int u = 0; u < P.cam.width; ++u, ++p) {
        const double x = double(u) / P.cam.width, y = double(v) / P.cam.height;
        rho[p] = static_cast<float>(1.0 + a * (x - 0.5) + b * (y - 0.5) +
                                    0.15 * std::sin(f1 * 6.0 * x + ph) * std::cos(f2 * 5.0 * y));
      }
    }
    P.true_depths.push_back(rho);
  }
  P.poses = P.true_poses;
  P.depths = P.true_depths;
  for (int i = 0; i < o.num_keyframes; ++i) {
    for (int j = 0; j < o.num_keyframes; ++j) {
      if (i == j || std::abs(i - j) > o.max_edge_gap) continue;
      std::vector<Eigen::Vector2f> target(n), weight(n, Eigen::Vector2f::Ones());
      for (int v = 0, p = 0; v < P.cam.height; ++v) {
        for (int u = 0; u < P.cam.width; ++u, ++p) {
          ProjectionJacobians pj;
          if (ProjectGridPixel(P.cam, P.true_poses[i], P.true_poses[j], u, v, P.true_depths[i][p],
                               0.25, &pj)) {
            target[p] = pj.pi.cast<float>();
          } else {
            target[p].setZero();
            weight[p].setZero();
          }
        }
      }
      P.edge_i.push_back(i);
      P.edge_j.push_back(j);
      P.targets.push_back(std::move(target));
      P.weights.push_back(std::move(weight));
    }
  }
  return P;
}

}  // namespace perseus::slam

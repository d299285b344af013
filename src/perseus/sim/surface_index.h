// Ray casting and closest-point queries on a triangle mesh with Embree 3. The renderer casts its
// rays through it; trajectories use it to keep clear of the wall; tests use it to check that
// ground-truth depth lies on the surface. Thread-safe for concurrent queries after construction.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include <Eigen/Core>

namespace perseus::sim {

struct RayHit {
  bool valid = false;
  float t = 0;         // distance along the (unit) direction, mm
  uint32_t prim = 0;   // triangle index
  float u = 0, v = 0;  // barycentric coordinates of vertices 1 and 2
};

struct ClosestPointResult {
  double distance = std::numeric_limits<double>::infinity();
  uint32_t prim = 0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

class SurfaceIndex {
 public:
  SurfaceIndex(const std::vector<Eigen::Vector3f>& vertices,
               const std::vector<Eigen::Vector3i>& triangles);
  ~SurfaceIndex();
  SurfaceIndex(const SurfaceIndex&) = delete;
  SurfaceIndex& operator=(const SurfaceIndex&) = delete;

  // First hit of the ray origin + t dir, t in [t_near, t_far]; dir must be unit length.
  RayHit Intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float t_near = 0.f,
                   float t_far = std::numeric_limits<float>::infinity()) const;
  // Eight rays at once (same origin), faster for coherent rays; lanes with active[i] == false
  // are skipped.
  void Intersect8(const Eigen::Vector3f& origin, const Eigen::Vector3f* dirs, const bool* active,
                  RayHit* hits) const;

  // Closest point on the mesh within max_distance (distance = infinity when none).
  ClosestPointResult ClosestPoint(
      const Eigen::Vector3d& p,
      double max_distance = std::numeric_limits<double>::infinity()) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Closest point on triangle (a, b, c) to p (exact, all Voronoi regions).
Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c);

}  // namespace perseus::sim

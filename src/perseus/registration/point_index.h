// A k-d tree over a fixed set of 3D points (nanoflann behind a small interface) for the
// closest-point queries of ICP and of the evaluation metrics. Queries are const and thread-safe,
// so callers may run them in parallel (TBB) once the index is built.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

namespace perseus {

class PointIndex {
 public:
  // Builds the tree over a copy of `points` (any unit). An empty set is allowed; every query on it
  // then finds nothing.
  explicit PointIndex(std::vector<Eigen::Vector3f> points);
  ~PointIndex();
  PointIndex(const PointIndex&) = delete;
  PointIndex& operator=(const PointIndex&) = delete;

  // The closest point to `query`: its index and the squared distance, or false when the index is
  // empty. With max_distance > 0, only points within that distance count.
  bool Nearest(const Eigen::Vector3f& query, uint32_t* index, float* distance_sq,
               float max_distance = -1.0f) const;

  // The k closest points, nearest first (fewer when the set is smaller).
  void KNearest(const Eigen::Vector3f& query, int k, std::vector<uint32_t>* indices,
                std::vector<float>* distances_sq) const;

  // Whether any point lies within `radius` of `query` (cheaper than counting them).
  bool AnyWithin(const Eigen::Vector3f& query, float radius) const;

  const std::vector<Eigen::Vector3f>& points() const;
  size_t size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A permutation that visits the points in Morton (Z) order, so consecutive queries hit nearby
// parts of a tree: for a million points in arbitrary order this makes batched queries several
// times faster than visiting them as given.
std::vector<uint32_t> SpatialOrder(const std::vector<Eigen::Vector3f>& points);

// Unit normals by principal component analysis of each point's k nearest neighbours (the
// direction of least spread). The sign is arbitrary; point-to-plane distances do not depend on
// it. A point with fewer than 3 neighbours gets a zero normal.
std::vector<Eigen::Vector3f> EstimateNormals(const PointIndex& index, int k);

}  // namespace perseus

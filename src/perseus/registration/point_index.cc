#include "perseus/registration/point_index.h"

#include <algorithm>
#include <limits>
#include <utility>

#include <Eigen/Geometry>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <Eigen/Eigenvalues>
#include <nanoflann.hpp>

namespace perseus {

namespace {

// The dataset adaptor nanoflann asks for.
struct CloudAdaptor {
  const std::vector<Eigen::Vector3f>* points;
  size_t kdtree_get_point_count() const { return points->size(); }
  float kdtree_get_pt(uint32_t i, size_t dim) const { return (*points)[i][dim]; }
  template <class Bbox>
  bool kdtree_get_bbox(Bbox& /*bb*/) const {
    return false;
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudAdaptor>,
                                                 CloudAdaptor, 3, uint32_t>;

// Stops at the first point found within the radius.
class AnyResultSet {
 public:
  explicit AnyResultSet(float radius_sq) : radius_sq_(radius_sq) {}
  void init() {}
  void clear() {}
  size_t size() const { return found_ ? 1 : 0; }
  bool full() const { return found_; }
  bool addPoint(float dist, uint32_t /*index*/) {
    if (dist < radius_sq_) found_ = true;
    return !found_;
  }
  float worstDist() const { return radius_sq_; }
  bool found() const { return found_; }

 private:
  float radius_sq_;
  bool found_ = false;
};

// Spreads the low 21 bits of x to every third bit (for a 63-bit Morton code).
uint64_t Spread(uint64_t x) {
  x &= 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}

}  // namespace

std::vector<uint32_t> SpatialOrder(const std::vector<Eigen::Vector3f>& pts) {
  Eigen::AlignedBox3f box;
  for (const auto& p : pts) box.extend(p);
  const Eigen::Vector3f lo = box.min();
  const float extent = std::max(box.sizes().maxCoeff(), 1e-20f);
  const float scale = static_cast<float>((1 << 21) - 1) / extent;
  std::vector<std::pair<uint64_t, uint32_t>> keys(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3f q = (pts[i] - lo) * scale;
    keys[i] = {Spread(static_cast<uint64_t>(q.x())) | Spread(static_cast<uint64_t>(q.y())) << 1 |
                   Spread(static_cast<uint64_t>(q.z())) << 2,
               static_cast<uint32_t>(i)};
  }
  std::sort(keys.begin(), keys.end());
  std::vector<uint32_t> order(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) order[i] = keys[i].second;
  return order;
}

struct PointIndex::Impl {
  std::vector<Eigen::Vector3f> points;  // as given
  std::vector<Eigen::Vector3f> sorted;  // in spatial order, what the tree holds
  std::vector<uint32_t> original;       // sorted index -> given index
  CloudAdaptor adaptor;
  std::unique_ptr<Tree> tree;
};

PointIndex::PointIndex(std::vector<Eigen::Vector3f> points) : impl_(std::make_unique<Impl>()) {
  impl_->points = std::move(points);
  impl_->original = SpatialOrder(impl_->points);
  impl_->sorted.resize(impl_->points.size());
  for (size_t i = 0; i < impl_->points.size(); ++i)
    impl_->sorted[i] = impl_->points[impl_->original[i]];
  impl_->adaptor.points = &impl_->sorted;
  impl_->tree = std::make_unique<Tree>(3, impl_->adaptor,
                                       nanoflann::KDTreeSingleIndexAdaptorParams(/*leaf=*/16));
}

PointIndex::~PointIndex() = default;

const std::vector<Eigen::Vector3f>& PointIndex::points() const { return impl_->points; }
size_t PointIndex::size() const { return impl_->points.size(); }

bool PointIndex::Nearest(const Eigen::Vector3f& query, uint32_t* index, float* distance_sq,
                         float max_distance) const {
  if (impl_->points.empty()) return false;
  uint32_t i = 0;
  float d = std::numeric_limits<float>::max();
  nanoflann::KNNResultSet<float, uint32_t> result(1);
  result.init(&i, &d);
  if (max_distance > 0) {
    // Seeding the worst distance prunes the search to the ball.
    d = max_distance * max_distance;
  }
  impl_->tree->findNeighbors(result, query.data(), nanoflann::SearchParams());
  if (result.size() == 0) return false;
  if (max_distance > 0 && d > max_distance * max_distance) return false;
  *index = impl_->original[i];
  *distance_sq = d;
  return true;
}

void PointIndex::KNearest(const Eigen::Vector3f& query, int k, std::vector<uint32_t>* indices,
                          std::vector<float>* distances_sq) const {
  const size_t n = std::min<size_t>(std::max(k, 0), impl_->points.size());
  indices->resize(n);
  distances_sq->resize(n);
  if (n == 0) return;
  const size_t found =
      impl_->tree->knnSearch(query.data(), n, indices->data(), distances_sq->data());
  indices->resize(found);
  distances_sq->resize(found);
  for (auto& i : *indices) i = impl_->original[i];
}

bool PointIndex::AnyWithin(const Eigen::Vector3f& query, float radius) const {
  if (impl_->points.empty()) return false;
  AnyResultSet result(radius * radius);
  impl_->tree->findNeighbors(result, query.data(), nanoflann::SearchParams());
  return result.found();
}

std::vector<Eigen::Vector3f> EstimateNormals(const PointIndex& index, int k) {
  const auto& pts = index.points();
  std::vector<Eigen::Vector3f> normals(pts.size(), Eigen::Vector3f::Zero());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, pts.size(), 1024),
                    [&](const tbb::blocked_range<size_t>& range) {
                      std::vector<uint32_t> nn;
                      std::vector<float> d2;
                      for (size_t i = range.begin(); i != range.end(); ++i) {
                        index.KNearest(pts[i], k, &nn, &d2);
                        if (nn.size() < 3) continue;
                        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
                        for (uint32_t j : nn) mean += pts[j].cast<double>();
                        mean /= static_cast<double>(nn.size());
                        Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
                        for (uint32_t j : nn) {
                          const Eigen::Vector3d d = pts[j].cast<double>() - mean;
                          cov += d * d.transpose();
                        }
                        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
                        normals[i] = es.eigenvectors().col(0).cast<float>();
                      }
                    });
  return normals;
}

}  // namespace perseus

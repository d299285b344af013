#include "perseus/geometry/umeyama.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "perseus/util/check.h"

namespace perseus {

AlignmentResult AlignUmeyama(const std::vector<Vec3>& src, const std::vector<Vec3>& dst,
                             bool with_scale) {
  PERSEUS_CHECK_EQ(src.size(), dst.size(), "Umeyama alignment: point counts differ");
  PERSEUS_CHECK_GE(src.size(), 3u, "Umeyama alignment needs at least 3 point pairs");
  const int n = static_cast<int>(src.size());
  Eigen::Matrix3Xd a(3, n), b(3, n);
  for (int i = 0; i < n; ++i) {
    PERSEUS_CHECK(src[i].allFinite() && dst[i].allFinite(),
                  "Umeyama alignment: point pair {} is not finite", i);
    a.col(i) = src[i];
    b.col(i) = dst[i];
  }
  // Degenerate configurations (all points on a line) leave the rotation undetermined.
  const Eigen::Matrix3Xd centred = a.colwise() - a.rowwise().mean();
  Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(centred);
  const Eigen::Vector3d sv = svd.singularValues();
  PERSEUS_CHECK(sv[0] > 0 && sv[1] > 1e-9 * sv[0],
                "Umeyama alignment: the {} source points are collinear or coincident", n);

  const Eigen::Matrix4d m = Eigen::umeyama(a, b, with_scale);
  const double scale = m.topLeftCorner<3, 3>().col(0).norm();
  AlignmentResult result;
  result.dst_from_src =
      Sim3(scale, Mat3(m.topLeftCorner<3, 3>() / scale), Vec3(m.topRightCorner<3, 1>()));
  double sum_sq = 0;
  for (int i = 0; i < n; ++i) {
    const double e = (dst[i] - result.dst_from_src * src[i]).norm();
    sum_sq += e * e;
    result.max_error = std::max(result.max_error, e);
  }
  result.rmse = std::sqrt(sum_sq / n);
  result.num_points = n;
  return result;
}

}  // namespace perseus

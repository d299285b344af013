#include "perseus/geometry/principal_axes.h"

#include <cmath>

#include <gtest/gtest.h>

namespace perseus {
namespace {

// An elliptic tube along (1, 1, 0)/√2: 40 long, half-axes 6 along z and 3 across.
template <typename Point>
std::vector<Point> Tube() {
  const Eigen::Vector3d along = Eigen::Vector3d(1, 1, 0).normalized(), wide(0, 0, 1),
                        narrow = along.cross(wide);
  std::vector<Point> points;
  for (int i = 0; i <= 200; ++i) {
    for (int k = 0; k < 36; ++k) {
      const double a = 2 * M_PI * k / 36;
      const Eigen::Vector3d p = Eigen::Vector3d(5, -2, 1) + (-20 + 0.2 * i) * along +
                                6 * std::cos(a) * wide + 3 * std::sin(a) * narrow;
      points.push_back(p.cast<typename Point::Scalar>());
    }
  }
  return points;
}

template <typename Point>
void ExpectTubeAxes() {
  Eigen::Vector3d mean;
  const Eigen::Matrix3d axes = PrincipalAxes(Tube<Point>(), &mean);
  EXPECT_NEAR((mean - Eigen::Vector3d(5, -2, 1)).norm(), 0.0, 1e-4);
  EXPECT_NEAR(std::abs(axes.col(0).dot(Eigen::Vector3d(1, 1, 0).normalized())), 1.0, 1e-6);
  EXPECT_NEAR(std::abs(axes.col(1).z()), 1.0, 1e-6);
  EXPECT_NEAR(axes.determinant(), 1.0, 1e-9);  // right-handed
}

TEST(PrincipalAxes, FindTheTubesLengthThenItsWidthForFloatAndDoublePoints) {
  ExpectTubeAxes<Eigen::Vector3f>();
  ExpectTubeAxes<Eigen::Vector3d>();
}

TEST(PrincipalAxes, EmptySetIsTheIdentityAtTheOrigin) {
  Eigen::Vector3d mean(1, 2, 3);
  EXPECT_TRUE(PrincipalAxes(std::vector<Eigen::Vector3d>{}, &mean).isIdentity());
  EXPECT_TRUE(mean.isZero());
}

}  // namespace
}  // namespace perseus

#include "perseus/registration/hand_eye.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "perseus/geometry/so3.h"
#include "perseus/util/check.h"
#include "perseus/util/logging.h"

namespace perseus::registration {

bool HandEyeOptions::Check() const {
  return max_pair_gap >= 1 && min_pair_rotation_deg >= 0 && max_time_gap_ns > 0;
}

HandEyeResult CalibrateHandEye(const std::vector<SE3>& base_from_ee,
                               const std::vector<SE3>& world_from_cam,
                               const HandEyeOptions& options) {
  PERSEUS_REQUIRE(options.Check());
  PERSEUS_CHECK_EQ(base_from_ee.size(), world_from_cam.size(),
                   "hand-eye: robot and camera pose counts");
  const int n = static_cast<int>(base_from_ee.size());
  PERSEUS_CHECK_GE(n, 3, "hand-eye: synchronised robot/camera poses");

  // Motion pairs with enough rotation.
  struct Motion {
    SE3 A, B;
  };
  std::vector<Motion> motions;
  const double min_rot = options.min_pair_rotation_deg * M_PI / 180.0;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n && j <= i + options.max_pair_gap; ++j) {
      const SE3 A = base_from_ee[i].Inverse() * base_from_ee[j];
      const SE3 B = world_from_cam[i].Inverse() * world_from_cam[j];
      if (A.RotationAngle() >= min_rot) motions.push_back({A, B});
    }
  }
  PERSEUS_CHECK_GE(motions.size(), 2u,
                   "hand-eye: motion pairs rotating by at least {} degrees (the robot must "
                   "rotate the endoscope between views)",
                   options.min_pair_rotation_deg);

  // Rotation (Park–Martin): R_A = R_X R_B R_Xᵀ, so the rotation vectors satisfy
  // log(R_A) = R_X log(R_B); the least-squares R_X over all pairs is an orthogonal Procrustes
  // problem, solved in closed form by an SVD.
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (const Motion& m : motions) {
    H += so3::Log(m.B.rotation()) * so3::Log(m.A.rotation()).transpose();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d sv = svd.singularValues();
  PERSEUS_CHECK(sv[1] > 1e-6 * sv[0],
                "hand-eye: all robot motions rotate about one axis; rotate about at least two");
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() > 0 ? 1.0 : -1.0;
  const Eigen::Matrix3d R_X = svd.matrixV() * D * svd.matrixU().transpose();

  // Translation (and scale): (R_A − I) t_X − s R_X t_B = −t_A for every pair.
  const int unknowns = options.estimate_scale ? 4 : 3;
  Eigen::MatrixXd M(3 * motions.size(), unknowns);
  Eigen::VectorXd rhs(3 * motions.size());
  for (size_t k = 0; k < motions.size(); ++k) {
    const Motion& m = motions[k];
    M.block<3, 3>(3 * k, 0) = m.A.rotation_matrix() - Eigen::Matrix3d::Identity();
    if (options.estimate_scale) {
      M.block<3, 1>(3 * k, 3) = -R_X * m.B.translation();
      rhs.segment<3>(3 * k) = -m.A.translation();
    } else {
      rhs.segment<3>(3 * k) = R_X * m.B.translation() - m.A.translation();
    }
  }
  const Eigen::VectorXd x = M.colPivHouseholderQr().solve(rhs);
  HandEyeResult result;
  result.scale = options.estimate_scale ? x[3] : 1.0;
  PERSEUS_CHECK(result.scale > 0, "hand-eye: estimated a non-positive trajectory scale ({})",
                result.scale);
  result.ee_from_cam = SE3(R_X, x.head<3>());
  result.num_poses = n;
  result.num_motions = static_cast<int>(motions.size());

  double sum_r = 0, sum_t = 0;
  for (const Motion& m : motions) {
    const SE3 B_metric(m.B.rotation(), result.scale * m.B.translation());
    const SE3 lhs = m.A * result.ee_from_cam;
    const SE3 rhs_pose = result.ee_from_cam * B_metric;
    const SE3 d = lhs.Inverse() * rhs_pose;
    sum_r += std::pow(d.RotationAngle() * 180.0 / M_PI, 2);
    sum_t += (lhs.translation() - rhs_pose.translation()).squaredNorm();
  }
  result.rotation_rmse_deg = std::sqrt(sum_r / motions.size());
  result.translation_rmse_mm = std::sqrt(sum_t / motions.size());
  return result;
}

HandEyeResult CalibrateHandEye(const Trajectory& base_from_ee, const Trajectory& world_from_cam,
                               int64_t robot_time_offset_ns, const HandEyeOptions& options) {
  PERSEUS_CHECK(!base_from_ee.empty() && !world_from_cam.empty(),
                "hand-eye: robot log and camera trajectory must not be empty");
  std::vector<SE3> robot, camera;
  int skipped = 0;
  for (const StampedPose& cam : world_from_cam.poses()) {
    const int64_t t_robot = cam.t_ns + robot_time_offset_ns;
    const auto pose = base_from_ee.At(t_robot);
    if (!pose) {
      ++skipped;
      continue;
    }
    // Only interpolate across short gaps of the log (a pose logged at the camera's instant,
    // e.g. one per checkerboard view, needs no interpolation however sparse the log).
    const auto& samples = base_from_ee.poses();
    auto it = std::lower_bound(samples.begin(), samples.end(), t_robot,
                               [](const StampedPose& p, int64_t t) { return p.t_ns < t; });
    int64_t gap = 0;
    if (it != samples.end() && it != samples.begin() && it->t_ns != t_robot) {
      gap = it->t_ns - (it - 1)->t_ns;
    }
    if (gap > options.max_time_gap_ns) {
      ++skipped;
      continue;
    }
    robot.push_back(*pose);
    camera.push_back(cam.pose);
  }
  PERSEUS_CHECK(robot.size() >= 3,
                "hand-eye: only {} of {} camera poses fall inside the robot log's time span "
                "[{:.3f}, {:.3f}] s (robot_t = camera_t + {:.3f} s); check the clocks",
                robot.size(), world_from_cam.size(), base_from_ee.start_ns() * 1e-9,
                base_from_ee.end_ns() * 1e-9, robot_time_offset_ns * 1e-9);
  if (skipped > 0) {
    PERSEUS_LOG_WARN("hand-eye: {} camera poses had no robot pose close in time and were skipped",
                     skipped);
  }
  return CalibrateHandEye(robot, camera, options);
}

}  // namespace perseus::registration

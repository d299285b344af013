#include "perseus/registration/registration_picture.h"

#include <cmath>

#include <gtest/gtest.h>

namespace perseus::registration {
namespace {

// A robot that holds the camera along a gentle curve for 10 s, sampled at 100 Hz.
Trajectory RobotLog() {
  std::vector<StampedPose> poses;
  for (int i = 0; i <= 1000; ++i) {
    const double t = 0.01 * i;
    poses.push_back({static_cast<int64_t>(t * 1e9),
                     SE3(Eigen::Quaterniond::Identity(), Vec3(4 * t, 3 * std::sin(0.5 * t), 1))});
  }
  return Trajectory(std::move(poses));
}

TEST(RegistrationPicture, TrackPairsEachPoseWithTheRobotsCamera) {
  const Trajectory robot = RobotLog();
  const SE3 ee_from_cam(Eigen::Quaterniond::Identity(), Vec3(0, 0, 2));
  TrajectoryAlignment alignment;
  alignment.base_from_slam = Sim3(2.0, Eigen::Quaterniond::Identity(), Vec3(1, 0, 0));
  alignment.time_offset_ns = 500'000'000;  // the robot's clock 0.5 s ahead
  // SLAM's poses: the robot's camera through the inverse similarity, at SLAM time, from 1 s to
  // 12 s (the last 2.5 s beyond the log once shifted).
  std::vector<StampedPose> slam;
  for (int i = 0; i <= 110; ++i) {
    const int64_t t_ns = static_cast<int64_t>((1.0 + 0.1 * i) * 1e9);
    const auto r = robot.At(t_ns + alignment.time_offset_ns);
    const Vec3 c = r ? (*r * ee_from_cam).translation() : Vec3(0, 0, 0);
    slam.push_back(
        {t_ns, SE3(Eigen::Quaterniond::Identity(), alignment.base_from_slam.Inverse() * c)});
  }
  const RegistrationTrack track =
      MakeRegistrationTrack(Trajectory(slam), robot, ee_from_cam, alignment, nullptr);
  ASSERT_EQ(track.t_s.size(), 86u);  // 1.0 .. 9.5 s in SLAM time
  EXPECT_DOUBLE_EQ(track.t_s.front(), 0.0);
  EXPECT_NEAR(track.t_s.back(), 8.5, 1e-9);
  EXPECT_TRUE(track.corrected_mm.empty());
  for (size_t i = 0; i < track.t_s.size(); ++i) {
    EXPECT_NEAR((track.registered_mm[i] - track.robot_mm[i]).norm(), 0.0, 1e-9) << i;
    EXPECT_NEAR(track.robot_mm[i].z(), 3.0, 1e-9);  // the camera 2 mm beyond the flange
  }
  // Smoothed over ±0.15 s, a smooth path stays where it is (a line fits it to its curvature).
  const RegistrationTrack smoothed =
      MakeRegistrationTrack(Trajectory(slam), robot, ee_from_cam, alignment, nullptr, 150'000'000);
  ASSERT_EQ(smoothed.t_s.size(), track.t_s.size());
  EXPECT_DOUBLE_EQ(smoothed.smoothing_half_window_s, 0.15);
  for (size_t i = 0; i < track.t_s.size(); ++i) {
    EXPECT_NEAR((smoothed.robot_mm[i] - track.robot_mm[i]).norm(), 0.0, 0.01) << i;
  }
}

// Pixels near `bgr` (anti-aliased lines blend into the background at their edges).
int Count(const cv::Mat& image, const cv::Rect& area, const cv::Vec3b& bgr) {
  int n = 0;
  for (int v = area.y; v < area.br().y; ++v) {
    for (int u = area.x; u < area.br().x; ++u) {
      const cv::Vec3b c = image.at<cv::Vec3b>(v, u);
      n += std::abs(c[0] - bgr[0]) + std::abs(c[1] - bgr[1]) + std::abs(c[2] - bgr[2]) < 60;
    }
  }
  return n;
}

TEST(RegistrationPicture, DrawsThePathsTheDistancesAndTheDrift) {
  RegistrationTrack track;
  for (int i = 0; i <= 200; ++i) {
    const double t = 0.05 * i;
    track.t_s.push_back(t);
    track.robot_mm.emplace_back(4 * t, 3 * std::sin(0.5 * t), 1);
    track.registered_mm.push_back(track.robot_mm.back() * 1.02);
    track.corrected_mm.push_back(track.robot_mm.back() + Vec3(0.05, 0, 0));
  }
  track.knot_t_s = {0, 5, 10};
  track.knot_scale = {0.99, 1.0, 1.02};
  const cv::Mat image = RenderRegistrationPicture(track, "registration", 1600, 560);
  ASSERT_EQ(image.size(), cv::Size(1600, 560));
  const cv::Rect left(0, 60, 600, 440), right(720, 60, 880, 440);
  const cv::Vec3b robot(200, 120, 0), orange(0, 140, 255);
  EXPECT_GT(Count(image, left, robot), 200) << "the robot's path";
  EXPECT_GT(Count(image, left, orange), 100) << "SLAM's path over it";
  EXPECT_GT(Count(image, right, orange), 200) << "the distances and the drift";

  // Nothing to draw: a picture that says so, not a crash.
  const cv::Mat empty = RenderRegistrationPicture({}, "nothing", 1600, 560);
  EXPECT_EQ(empty.size(), cv::Size(1600, 560));
}

}  // namespace
}  // namespace perseus::registration

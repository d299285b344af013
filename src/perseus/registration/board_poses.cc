#include "perseus/registration/board_poses.h"

#include <filesystem>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "perseus/io/dataset.h"
#include "perseus/util/check.h"
#include "perseus/util/logging.h"

namespace perseus::registration {

namespace fs = std::filesystem;

BoardPoseSequence EstimateBoardPoses(const std::string& dir, const CameraModel& camera,
                                     const CheckerboardOptions& board, const Trajectory& robot,
                                     double max_rms_px) {
  PERSEUS_CHECK(fs::is_directory(dir), "handeye: {} is not a folder of checkerboard images", dir);
  const std::vector<std::string> images = ListImages(dir);
  PERSEUS_CHECK(!images.empty(), "handeye: no images in {}", dir);
  std::vector<int64_t> t_ns;
  const std::string stamps = (fs::path(dir) / "timestamps.txt").string();
  if (fs::exists(stamps)) {
    t_ns = ReadTimestamps(stamps);
    PERSEUS_CHECK(t_ns.size() == images.size(), "handeye: {} has {} times for {} images", stamps,
                  t_ns.size(), images.size());
  } else {
    PERSEUS_CHECK(robot.size() == images.size(),
                  "handeye: {} has no timestamps.txt, so image k is paired with robot pose k, "
                  "but there are {} images and {} robot poses",
                  dir, images.size(), robot.size());
    for (const StampedPose& p : robot.poses()) t_ns.push_back(p.t_ns);
  }

  BoardPoseSequence seq;
  std::vector<StampedPose> poses;
  for (size_t i = 0; i < images.size(); ++i) {
    BoardView v;
    v.image = images[i];
    v.t_ns = t_ns[i];
    const cv::Mat image = cv::imread(images[i], cv::IMREAD_COLOR);
    PERSEUS_CHECK(!image.empty(), "handeye: cannot read image {}", images[i]);
    PERSEUS_CHECK(image.cols == camera.width() && image.rows == camera.height(),
                  "handeye: {} is {}x{}, but the camera calibration is for {}x{} images", images[i],
                  image.cols, image.rows, camera.width(), camera.height());
    const BoardDetection det = DetectCheckerboard(image, board);
    if (!det.found) {
      v.reason = det.reason.empty() ? "no board" : det.reason;
    } else {
      const BoardPose pose = EstimateBoardPose(camera, det.corners, board, image);
      v.rms_px = pose.rms_px;
      v.flipped = pose.flipped;
      if (pose.rms_px > max_rms_px) {
        v.reason =
            fmt::format("corners reproject with {:.2f} px RMS (> {:.2f})", pose.rms_px, max_rms_px);
      } else {
        v.used = true;
        poses.push_back({v.t_ns, pose.cam_from_board.Inverse()});
      }
    }
    if (!v.used) PERSEUS_LOG_DEBUG("handeye: {} not used: {}", images[i], v.reason);
    seq.views.push_back(v);
  }
  std::sort(poses.begin(), poses.end(),
            [](const StampedPose& a, const StampedPose& b) { return a.t_ns < b.t_ns; });
  for (size_t i = 1; i < poses.size(); ++i) {
    PERSEUS_CHECK(poses[i].t_ns > poses[i - 1].t_ns, "handeye: two images of {} share the time {}",
                  dir, poses[i].t_ns);
  }
  seq.board_from_cam = Trajectory(std::move(poses));
  return seq;
}

}  // namespace perseus::registration

// Camera poses of a hand-eye calibration sequence from checkerboard images (DESIGN §8): the
// robot moves the endoscope over a fixed board, each image gives board_from_cam by PnP through
// the calibrated lens, and `CalibrateHandEye` pairs them with the robot log.
//
//   const BoardPoseSequence seq = EstimateBoardPoses("calib/", camera, board, robot);
//   const HandEyeResult r = CalibrateHandEye(robot, seq.board_from_cam, 0);
//
// Image times: `timestamps.txt` in the folder (t_ns per image, on the robot log's clock), or,
// without it, the k-th image is the k-th sample of the robot log (one pose recorded per image).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "perseus/camera/calibration.h"
#include "perseus/camera/camera_model.h"
#include "perseus/geometry/trajectory.h"

namespace perseus::registration {

struct BoardView {
  std::string image;
  int64_t t_ns = 0;
  bool used = false;
  double rms_px = 0.0;   // reprojection RMS of the corners at the PnP pose
  bool flipped = false;  // the detector listed the corners from the far end (fixed)
  std::string reason;    // why not used
};

struct BoardPoseSequence {
  Trajectory board_from_cam;  // the used views, world = board (mm)
  std::vector<BoardView> views;
};

// Views whose corners reproject worse than max_rms_px are dropped (a wrong detection or a
// wrong calibration). Throws InputError for an unreadable folder or image, a folder of another
// size than the camera, or timestamps that match neither the images nor the robot log.
BoardPoseSequence EstimateBoardPoses(const std::string& dir, const CameraModel& camera,
                                     const CheckerboardOptions& board, const Trajectory& robot,
                                     double max_rms_px = 1.0);

}  // namespace perseus::registration

// perseus handeye — ee_from_cam (AX = XB) from a robot log and camera poses of the same motion.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "commands.h"
#include "perseus/camera/calibration_io.h"
#include "perseus/io/dataset.h"
#include "perseus/io/robot_log_io.h"
#include "perseus/io/trajectory_io.h"
#include "perseus/io/transform_io.h"
#include "perseus/registration/board_poses.h"
#include "perseus/registration/hand_eye.h"
#include "perseus/util/check.h"

namespace perseus::cli {

namespace {

struct HandEyeArgs {
  std::string robot;
  std::string poses;
  std::string checkerboard;
  std::string camera;
  std::string board;
  double square = 0.0;
  double max_rms_px = 1.0;
  std::string out = "handeye.yaml";
  bool scale = false;
  double time_offset_s = 0.0;
  registration::HandEyeOptions options;
};

// The board geometry from the options or, for a simulated dataset's calib/, its meta.yaml.
CheckerboardOptions BoardOf(const HandEyeArgs& args) {
  CheckerboardOptions board;
  DatasetMeta meta;
  const std::filesystem::path parent =
      std::filesystem::absolute(args.checkerboard).lexically_normal().parent_path();
  if (Dataset::IsDataset(parent.string())) meta = Dataset::Open(parent.string()).meta();
  if (!args.board.empty()) {
    ParseBoardSize(args.board, &board, "--board");
  } else {
    PERSEUS_CHECK(meta.board_cols > 0 && meta.board_rows > 0,
                  "--board: required with --checkerboard (COLSxROWS inner corners, e.g. 9x6)");
    board.cols = meta.board_cols;
    board.rows = meta.board_rows;
  }
  if (args.square > 0) {
    board.square_size = args.square;
  } else {
    PERSEUS_CHECK(meta.board_square_mm > 0,
                  "--square: required with --checkerboard (square size in mm)");
    board.square_size = meta.board_square_mm;
  }
  return board;
}

// Camera poses board_from_cam from the checkerboard views, with a line per dropped view.
Trajectory PosesFromCheckerboard(const HandEyeArgs& args, const Trajectory& robot) {
  PERSEUS_CHECK(!args.camera.empty(), "--camera: required with --checkerboard");
  const CameraCalibration calib = ReadCameraCalibration(args.camera);
  const CheckerboardOptions board = BoardOf(args);
  const registration::BoardPoseSequence seq = registration::EstimateBoardPoses(
      args.checkerboard, *calib.camera, board, robot, args.max_rms_px);
  std::printf("board poses from %s (%dx%d, %.3g mm squares): %zu of %zu views\n",
              args.checkerboard.c_str(), board.cols, board.rows, board.square_size,
              seq.board_from_cam.size(), seq.views.size());
  for (const registration::BoardView& v : seq.views) {
    if (!v.used) {
      std::printf("  skipped %s: %s\n", std::filesystem::path(v.image).filename().string().c_str(),
                  v.reason.c_str());
    }
  }
  return seq.board_from_cam;
}

void RunHandEye(const HandEyeArgs& args) {
  PERSEUS_CHECK(args.poses.empty() != args.checkerboard.empty(),
                "handeye: give the camera poses either as --poses TUM or as --checkerboard DIR");
  const Trajectory robot = ReadRobotLog(args.robot);
  const Trajectory camera =
      args.poses.empty() ? PosesFromCheckerboard(args, robot) : ReadTum(args.poses);
  registration::HandEyeOptions options = args.options;
  options.estimate_scale = args.scale;
  PERSEUS_CHECK(options.Check(), "handeye: invalid options");
  const auto offset_ns = static_cast<int64_t>(std::llround(args.time_offset_s * 1e9));
  const registration::HandEyeResult r =
      registration::CalibrateHandEye(robot, camera, offset_ns, options);
  WriteTransformYaml(args.out, "ee_from_cam", r.ee_from_cam.Matrix(),
                     {{"camera_scale", r.scale},
                      {"num_poses", r.num_poses},
                      {"num_motions", r.num_motions},
                      {"rotation_rmse_deg", r.rotation_rmse_deg},
                      {"translation_rmse_mm", r.translation_rmse_mm},
                      {"robot_time_offset_s", args.time_offset_s}});
  const Vec3 t = r.ee_from_cam.translation();
  const Eigen::AngleAxisd aa(r.ee_from_cam.rotation_matrix());
  const Vec3 rotvec = aa.axis() * aa.angle() * 180.0 / M_PI;
  std::printf("hand-eye (AX = XB, Park–Martin) from %d synchronised poses, %d motions\n",
              r.num_poses, r.num_motions);
  std::printf("  %-24s %10.3f %10.3f %10.3f mm\n", "ee_from_cam translation", t.x(), t.y(), t.z());
  std::printf("  %-24s %10.3f %10.3f %10.3f deg (rotation vector)\n", "ee_from_cam rotation",
              rotvec.x(), rotvec.y(), rotvec.z());
  if (args.scale) std::printf("  %-24s %10.6f mm per trajectory unit\n", "camera scale", r.scale);
  std::printf("  %-24s %10.4f deg\n", "rotation residual RMS", r.rotation_rmse_deg);
  std::printf("  %-24s %10.4f mm\n", "translation residual RMS", r.translation_rmse_mm);
  std::printf("written %s\n", args.out.c_str());
}

}  // namespace

void AddHandEyeCommand(CLI::App& app) {
  auto args = std::make_shared<HandEyeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "handeye", "Hand-eye calibration ee_from_cam (AX = XB) from a robot log and camera poses");
  cmd->add_option("--robot", args->robot, "Robot log: CSV t_ns,x_mm,...,qw (base_from_ee) or TUM")
      ->required();
  cmd->add_option("--poses", args->poses,
                  "Camera poses world_from_cam (TUM), e.g. a SLAM run (with --scale)");
  cmd->add_option("--checkerboard", args->checkerboard,
                  "Or: a folder of checkerboard images taken as the robot moved over a fixed "
                  "board (times in its timestamps.txt, else image k = robot pose k)");
  cmd->add_option("--camera", args->camera, "Camera calibration YAML (with --checkerboard)");
  cmd->add_option("--board", args->board,
                  "Inner corners COLSxROWS (default: the dataset's meta.yaml)");
  cmd->add_option("--square", args->square, "Square size in mm (default: the dataset's meta.yaml)")
      ->check(GreaterThan(0));
  cmd->add_option("--max-rms", args->max_rms_px,
                  "Drop views whose corners reproject worse than this (px)")
      ->capture_default_str()
      ->check(GreaterThan(0));
  cmd->add_option("-o,--out", args->out, "Output YAML (ee_from_cam and residuals)")
      ->capture_default_str();
  cmd->add_flag("--scale", args->scale,
                "Estimate the camera trajectory's scale (SLAM poses are not metric)");
  cmd->add_option("--time-offset", args->time_offset_s, "Robot clock minus camera clock, seconds")
      ->capture_default_str();
  cmd->add_option("--max-gap", args->options.max_pair_gap, "Pair each pose with the next N poses")
      ->capture_default_str()
      ->check(GreaterThan(0));
  cmd->add_option("--min-rotation", args->options.min_pair_rotation_deg,
                  "Ignore motion pairs rotating less than this (deg)")
      ->capture_default_str()
      ->check(AtLeast(0));
  cmd->callback([args] { RunHandEye(*args); });
}

}  // namespace perseus::cli

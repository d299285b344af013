// perseus handeye — ee_from_cam (AX = XB) from a robot log and camera poses of the same motion.
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "perseus/io/robot_log_io.h"
#include "perseus/io/trajectory_io.h"
#include "perseus/io/transform_io.h"
#include "perseus/registration/hand_eye.h"
#include "perseus/util/check.h"

namespace perseus::cli {

namespace {

struct HandEyeArgs {
  std::string robot;
  std::string poses;
  std::string out = "handeye.yaml";
  bool scale = false;
  double time_offset_s = 0.0;
  registration::HandEyeOptions options;
};

void RunHandEye(const HandEyeArgs& args) {
  const Trajectory robot = ReadRobotLog(args.robot);
  const Trajectory camera = ReadTum(args.poses);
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
  const Vec3 rpy = r.ee_from_cam.rotation_matrix().eulerAngles(2, 1, 0) * 180.0 / M_PI;
  std::printf("hand-eye (AX = XB, Park–Martin) from %d synchronised poses, %d motions\n",
              r.num_poses, r.num_motions);
  std::printf("  %-24s %10.3f %10.3f %10.3f mm\n", "ee_from_cam translation", t.x(), t.y(),
              t.z());
  std::printf("  %-24s %10.3f %10.3f %10.3f deg (z, y, x)\n", "ee_from_cam rotation", rpy.x(),
              rpy.y(), rpy.z());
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
                  "Camera poses world_from_cam (TUM), e.g. checkerboard views or a SLAM run")
      ->required();
  cmd->add_option("-o,--out", args->out, "Output YAML (ee_from_cam and residuals)")
      ->capture_default_str();
  cmd->add_flag("--scale", args->scale,
                "Estimate the camera trajectory's scale (SLAM poses are not metric)");
  cmd->add_option("--time-offset", args->time_offset_s,
                  "Robot clock minus camera clock, seconds")
      ->capture_default_str();
  cmd->add_option("--max-gap", args->options.max_pair_gap,
                  "Pair each pose with the next N poses")
      ->capture_default_str();
  cmd->add_option("--min-rotation", args->options.min_pair_rotation_deg,
                  "Ignore motion pairs rotating less than this (deg)")
      ->capture_default_str();
  cmd->callback([args] { RunHandEye(*args); });
}

}  // namespace perseus::cli

// The simulator as a whole: renders a phantom along an exploration trajectory and writes the
// dataset folder of DESIGN §4 with complete ground truth:
//
//   meta.yaml          phantom, seed, units, sizes, every noise level, board geometry, the robot
//                      clock offset, base_from_ct, the effective camera under water
//   camera.yaml        the true (in-air) fisheye calibration
//   camera_water.yaml  submerged only: the true calibration under water (the fisheye model of
//                      the rays refracted at the flat port, what calibrating with the board
//                      under water gives)
//   timestamps.txt     t_ns of each frame, one per line
//   rgb/NNNNNN.png     8-bit BGR frames (and video.mp4 with --video)
//   depth/NNNNNN.tiff  CV_32F z in the camera frame, mm, 0 = no surface / outside the aperture
//   mask/NNNNNN.png    8-bit label maps (the phantom's labels)
//   poses_gt.tum       ct_from_cam at each frame time
//   ct_surface.ply     the whole phantom surface (mesh vertices: xyz mm, colour, label, normal)
//   ct_target.ply      the target-labelled surface only (label > 0)
//   robot.csv          base_from_ee at 100 Hz on the robot's own clock (t_robot = t_cam + offset),
//                      with kinematic noise; base_from_ee = base_from_ct * ct_from_cam *
//                      cam_from_ee
//   handeye_gt.yaml    the hidden ee_from_cam (4x4, mm)
//   fiducials.csv      five pairs of wall points 8–30 mm apart with their true distances (mm),
//                      each seen within 20 mm of the camera in several frames
//   calib/NNNNNN.png   checkerboard images through the same camera (under water: the board too,
//                      through camera_water.yaml's camera), calib/cam_from_board.csv;
//                      calib/robot.csv: base_from_ee at each view (the robot holding the
//                      endoscope over a fixed board, kinematic noise), calib/timestamps.txt
//
// Everything is written into a temporary folder beside the output folder and renamed at the
// end, so bad options or an interruption leave no partial dataset.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "perseus/geometry/trajectory.h"
#include "perseus/sim/camera_path.h"
#include "perseus/sim/checkerboard.h"
#include "perseus/sim/phantom.h"
#include "perseus/sim/renderer.h"
#include "perseus/util/progress.h"

namespace perseus::sim {

struct RobotOptions {
  double rate_hz = 100.0;
  // Kinematic noise per sample: standard deviation per axis of the translation (mm) and of the
  // rotation vector (degrees).
  double noise_translation_mm = 0.15;
  double noise_rotation_deg = 0.06;
  // Clock offset range: t_robot = t_camera + offset, offset uniform in ±max (ms).
  double max_clock_offset_ms = 30.0;
  bool Check() const;
};

struct SimulatorOptions {
  PhantomKind phantom = PhantomKind::kCao;
  uint64_t seed = 1;
  int frames = 300;
  double fps = 30.0;
  int width = 640;
  int height = 480;
  Difficulty difficulty = Difficulty::kReal;
  bool submerged = false;
  bool video = false;               // also write video.mp4
  double mesh_spacing_mm = 0.25;    // phantom mesh (and ct_surface.ply) density
  double speed_mm_s = 4.0;          // forward speed of the exploration
  bool motion_blur = false;         // average 3 poses across a half-frame shutter
  bool depth_png16 = false;         // 16-bit PNG depth (scale in meta.yaml) instead of TIFF
  double depth_png16_scale = 0.01;  // mm per unit of the 16-bit depth
  int calib_images = 20;            // checkerboard images in calib/ (0: none)
  CheckerboardOptions board;
  RobotOptions robot;
  bool overwrite = false;  // replace an existing output folder
  // Progress bar (stream nullptr: silent, for tests).
  ProgressOptions progress{nullptr};
  // Checked between frames: when it becomes true, WriteDataset removes its temporary folder and
  // throws (the CLI sets it on Ctrl-C), so an interrupted run leaves nothing behind.
  const std::atomic<bool>* cancel = nullptr;
  bool Check() const;
};

// Changes whenever what the simulator writes for the same options changes (phantoms, rendering,
// fiducials): caches of rendered datasets (the benchmark's) compare it, and meta.yaml records it.
inline constexpr const char* kSimulatorVersion =
    "2026-12-23 exploration ends before a closed lumen";

// Everything about one simulated sequence except the images: the phantom, the camera, the
// trajectory and the robot — what WriteDataset writes, for tests that need it in memory.
struct SimulatedSequence {
  Phantom phantom;
  FisheyeCamera camera{16, 16, 1, 1, 0, 0, Eigen::Vector4d::Zero()};
  RenderOptions render;
  CameraPath path;
  std::vector<int64_t> frame_t_ns;
  Trajectory ct_from_cam;   // at the frame times
  Trajectory base_from_ee;  // robot log, robot clock
  SE3 ee_from_cam, base_from_ct;
  int64_t clock_offset_ns = 0;  // t_robot = t_camera + clock_offset_ns
};

SimulatedSequence MakeSequence(const SimulatorOptions& options);

struct DatasetSummary {
  std::string dir;
  int frames = 0;
  double seconds = 0;           // wall time
  double min_clearance_mm = 0;  // closest approach of the camera to the wall
  double path_length_mm = 0;
};

DatasetSummary WriteDataset(const SimulatorOptions& options, const std::string& dir);

}  // namespace perseus::sim

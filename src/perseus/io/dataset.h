// The dataset folder of DESIGN §4:
//
//   meta.yaml          fps, image size, depth scale, calibration board, ... (all optional here)
//   camera.yaml        the calibration (perseus/camera/calibration_io.h)
//   rgb/NNNNNN.png     frames (natural order), or video.mp4
//   timestamps.txt     t_ns of each frame, one per line ('#' comments; a value with a decimal
//                      point is read as seconds)
//   depth/             per-frame depth: NNNNNN.tiff (CV_32F mm) or NNNNNN.png (uint16, times
//                      meta.yaml's depth_scale_mm), matched to the frame by file stem
//   mask/              per-frame 8-bit label maps, matched by stem
//   poses_gt.tum, robot.csv, handeye_gt.yaml, ct_surface.ply, ct_target.ply, fiducials.csv,
//   calib/             checkerboard images (board size in meta.yaml: calibration_board)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace perseus {

struct DatasetMeta {
  double fps = 0.0;     // 0: not stated
  int image_width = 0;  // 0: not stated
  int image_height = 0;
  double depth_scale_mm = 1.0;  // mm per unit of a 16-bit depth PNG
  // Calibration board of calib/ (0: not stated).
  int board_cols = 0;
  int board_rows = 0;
  double board_square_mm = 0.0;
  // Radius of the endoscope's aperture (px) if the generator states it (0: not stated).
  double aperture_radius_px = 0.0;
};

class Dataset {
 public:
  // Opens and validates the folder: it must contain rgb/ (with images) or video.mp4; meta.yaml,
  // when present, must parse; timestamps.txt, when present, must have one time per frame (for
  // rgb/) and increase. Throws InputError naming the file and what is wrong.
  static Dataset Open(const std::string& dir);
  // Whether `dir` looks like a dataset folder (meta.yaml or timestamps.txt, and rgb/ or
  // video.mp4), as opposed to a plain image folder.
  static bool IsDataset(const std::string& dir);

  const std::string& dir() const { return dir_; }
  const DatasetMeta& meta() const { return meta_; }

  // dir/relative, whether it exists or not.
  std::string Path(const std::string& relative) const;
  bool Has(const std::string& relative) const;

  std::string camera_path() const { return Path("camera.yaml"); }
  std::string poses_gt_path() const { return Path("poses_gt.tum"); }
  std::string robot_log_path() const { return Path("robot.csv"); }
  std::string handeye_gt_path() const { return Path("handeye_gt.yaml"); }
  std::string ct_surface_path() const { return Path("ct_surface.ply"); }
  std::string ct_target_path() const { return Path("ct_target.ply"); }
  std::string fiducials_path() const { return Path("fiducials.csv"); }
  std::string calib_dir() const { return Path("calib"); }

  // Frames: rgb/ files in natural order (empty when the dataset has only a video).
  const std::vector<std::string>& rgb_files() const { return rgb_files_; }
  bool has_video() const { return !video_path_.empty(); }
  const std::string& video_path() const { return video_path_; }
  // From timestamps.txt; empty if the file is absent.
  const std::vector<int64_t>& timestamps() const { return timestamps_; }

  // Per-frame ground truth or priors, by frame index (rgb/ order; for a video dataset, the
  // depth/ and mask/ files in natural order). Empty Mat when the dataset has none for it.
  bool has_depth() const { return !depth_files_.empty(); }
  bool has_masks() const { return !mask_files_.empty(); }
  // CV_32F z-depth in mm (0 or NaN = invalid, as stored).
  cv::Mat ReadDepth(int64_t index) const;
  // CV_8U labels.
  cv::Mat ReadMask(int64_t index) const;
  std::string DepthFile(int64_t index) const;
  std::string MaskFile(int64_t index) const;

  // calib/ images in natural order (empty if none).
  std::vector<std::string> CalibImages() const;

 private:
  std::string dir_;
  DatasetMeta meta_;
  std::vector<std::string> rgb_files_;
  std::string video_path_;
  std::vector<int64_t> timestamps_;
  std::vector<std::string> depth_files_, mask_files_;  // aligned with frames; "" if missing
};

// The image files of a folder (png, jpg, jpeg, bmp, tif, tiff, case-insensitive) in natural
// order, as full paths. Throws InputError if the folder does not exist.
std::vector<std::string> ListImages(const std::string& dir);

// Reads timestamps.txt (see above). Throws InputError naming the line on a bad value or a time
// that does not increase.
std::vector<int64_t> ReadTimestamps(const std::string& path);

// Writes one t_ns per line, atomically.
void WriteTimestamps(const std::string& path, const std::vector<int64_t>& t_ns);

}  // namespace perseus

// Checkerboard calibration of an endoscope camera (fisheye by default, DESIGN §5), built for the
// images real endoscopes give: low resolution (320×320 is common), strong vignetting, the black
// circular border, blur, and a board that fills only part of the view.
//
//   CheckerboardCalibrator calib(options);
//   for (each image) calib.AddImage(name, image);     // detects the board, skips near-duplicates
//   CalibrationResult r = calib.Calibrate();            // drops ill-conditioned / outlier views
//   WriteCameraCalibration("camera.yaml", *r.camera, r.rms_px);
//   cv::imwrite("camera_coverage.png", calib.DrawReport(r));
//
// Board geometry: `cols` × `rows` INNER corners (OpenCV's pattern size), squares of
// `square_size` mm; corner (i, j) is at (i·s, j·s, 0) in the board frame.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "perseus/camera/camera_model.h"
#include "perseus/camera/preprocessor.h"
#include "perseus/geometry/se3.h"

namespace perseus {

struct CheckerboardOptions {
  // Inner corners along the board's x (columns) and y (rows), as in "--board 9x6".
  int cols = 9;
  int rows = 6;
  // Side of one square (mm).
  double square_size = 2.0;
  // OpenCV's sector-based detector (findChessboardCornersSB): the most robust on blurred,
  // low-contrast, distorted boards, but slow (~0.3 s at 320x320).
  bool use_sector_detector = true;
  // The classic detector (findChessboardCorners), tried first because it is fast.
  bool use_classic_fallback = true;
  // Images whose shorter side is below this are also tried at twice the size (the detectors
  // need a few pixels per square). Corners of either detector are refined with cornerSubPix.
  int upscale_below = 480;
  // Also run the sector-based detector on the doubled image: over a second per image, and it
  // rarely finds a board that the other three attempts miss.
  bool sector_upscaled = false;
  bool Check() const;
};

// Parses "9x6" into cols = 9, rows = 6; throws InputError naming `what` otherwise.
void ParseBoardSize(const std::string& text, CheckerboardOptions* board,
                    const std::string& what = "--board");

struct BoardDetection {
  bool found = false;
  std::vector<cv::Point2f> corners;  // cols·rows corners, row by row (OpenCV's order)
  std::string method;                // "sector", "sector x2", "classic", "classic x2"
  std::string reason;                // why not found
  double sharpness = 0.0;            // variance of the Laplacian (low: blurred)
};

// Finds the whole board in an 8-bit BGR or grey image.
BoardDetection DetectCheckerboard(const cv::Mat& image, const CheckerboardOptions& options);

struct CalibrationOptions {
  CheckerboardOptions board;
  // Lens model to estimate: kFisheye (OpenCV fisheye, k1..k4) or kPinhole (k1 k2 p1 p2 k3).
  CameraModelType model = CameraModelType::kFisheye;
  // Minimum number of views that must survive all checks.
  int min_views = 5;
  // A view is an outlier when its RMS exceeds max(outlier_factor × median view RMS,
  // min_outlier_rms_px); it is dropped and the calibration repeated (at most
  // max_outlier_rounds times).
  double outlier_factor = 3.0;
  double min_outlier_rms_px = 0.5;
  int max_outlier_rounds = 3;
  // A view whose corners move on average less than this (px) from an accepted view is a
  // near-duplicate (a still camera in a video) and is skipped.
  double duplicate_px = 3.0;
  // An image whose 64-px-wide thumbnail differs from the previous image's by less than this
  // mean grey level is a near-duplicate too, skipped before the (slow) board detection.
  double duplicate_grey = 1.0;
  // A view whose corners span less than this share of the image area is too small to constrain
  // anything and is dropped.
  double min_board_area = 0.004;
  // Warnings: the union of the boards should cover this share of the field of view, and the
  // outer ring (beyond 70% of the radius), where a fisheye's distortion is largest, should be
  // reached in this share of its sectors.
  double min_coverage = 0.5;
  double min_edge_coverage = 0.5;
  // The highest-order distortion terms (fisheye k3, k4; pinhole k3) are estimated only when
  // some corner gets this far from the centre towards the edge of the field of view (the
  // aperture circle or the image border, in the corner's direction); otherwise nothing
  // constrains them near the rim, where they extrapolate wildly (0.7 px on the simulator's
  // 320x320 boards, which reach 80%), so they are fixed at 0, with a warning.
  double full_model_min_reach = 0.9;
  // Field of view used for the coverage (raw pixels); invalid: detected from the images, and if
  // there is no border, the whole image.
  EndoscopeCircle circle;
  bool Check() const;
};

struct CalibrationView {
  std::string name;
  std::vector<cv::Point2f> corners;      // empty when no board was found
  std::string method;                    // detector that found it
  bool used = false;                     // part of the final calibration
  std::string status;                    // "used", or why it was dropped
  double rms_px = -1.0;                  // RMS reprojection error (px) in the last calibration
  std::vector<cv::Point2f> reprojected;  // corners projected with the final calibration
};

struct CalibrationResult {
  std::unique_ptr<CameraModel> camera;
  double rms_px = 0.0;  // over all corners of the used views
  std::vector<CalibrationView> views;
  int num_used = 0;
  double coverage = 0.0;       // share of the field of view inside the boards' hulls
  double edge_coverage = 0.0;  // share of outer-ring sectors with corners
  EndoscopeCircle circle;      // the field of view used for the coverage
  std::vector<std::string> warnings;
};

class CheckerboardCalibrator {
 public:
  explicit CheckerboardCalibrator(const CalibrationOptions& options);

  // Detects the board in an 8-bit image and records the view (found, no board, near-duplicate).
  // Throws InputError if the image size differs from the first image's.
  const CalibrationView& AddImage(const std::string& name, const cv::Mat& image);
  // Records a view whose corners were found elsewhere (cols·rows corners, OpenCV order).
  const CalibrationView& AddCorners(const std::string& name, const cv::Size& image_size,
                                    const std::vector<cv::Point2f>& corners);

  // Calibrates from the recorded views. Throws InputError when fewer than min_views usable
  // views exist (the message says how many images had a board and why the others were dropped).
  CalibrationResult Calibrate() const;

  // Picture of the coverage (board hulls over the per-pixel maximum of the images) and the
  // residuals (magnified), with the RMS, for writing next to the YAML.
  cv::Mat DrawReport(const CalibrationResult& result) const;

  const std::vector<CalibrationView>& views() const { return views_; }
  cv::Size image_size() const { return image_size_; }

 private:
  void CheckSize(const std::string& name, const cv::Size& size);
  CalibrationView& Record(CalibrationView view);

  CalibrationOptions options_;
  cv::Size image_size_;
  cv::Mat max_image_;   // grey per-pixel maximum of the images (background, circle detection)
  cv::Mat last_thumb_;  // thumbnail of the previous image (duplicate check)
  std::vector<CalibrationView> views_;
};

// The board's pose in a calibrated camera from its detected corners (PnP on the bearings, so it
// works for any lens model): cam_from_board in the board's units (mm), and the RMS reprojection
// error (px) of the corners. Throws InputError when the pose cannot be found.
//
// A detector may list the corners of a non-square board starting from either end (a 180° turn
// of the board frame), which would give views of one board inconsistent poses. With the image,
// the order is fixed by the board's colouring: corner (0, 0) is the inner corner whose outer
// diagonal square, (−1, −1), is black, so the squares between inner corners (i, j) and
// (i + 1, j + 1) are black when i + j is even (the simulator's boards and the common printed
// pattern). `flipped` says the detector's order was reversed.
struct BoardPose {
  SE3 cam_from_board;
  double rms_px = 0.0;
  bool flipped = false;
};
BoardPose EstimateBoardPose(const CameraModel& camera, const std::vector<cv::Point2f>& corners,
                            const CheckerboardOptions& board, const cv::Mat& image = cv::Mat());

// Largest difference (px) between where two cameras of the same size project the rays of the
// first camera's pixels inside `circle` (the whole image if invalid), sampled every `step` px:
// how far apart two calibrations are anywhere in the field of view.
double MaxProjectionDifference(const CameraModel& a, const CameraModel& b,
                               const EndoscopeCircle& circle = {}, int step = 2);

}  // namespace perseus

// Camera models: intrinsics plus a lens model that maps points in the camera frame (any unit;
// +z looks forward) to pixels. Pixel coordinates follow OpenCV: the centre of the top-left pixel
// is (0, 0).
//
// Two models, matching OpenCV exactly so calibrations are interchangeable:
//   Pinhole  — OpenCV's standard model, distortion (k1, k2, p1, p2, k3).
//   Fisheye  — OpenCV's fisheye model (Kannala–Brandt, k1..k4):
//              theta = atan2(|xy|, z), theta_d = theta (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸),
//              u = fx θ_d x/|xy| + cx, v = fy θ_d y/|xy| + cy.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>
#include <Eigen/LU>

namespace perseus {

using Vec2 = Eigen::Vector2d;
using Mat23 = Eigen::Matrix<double, 2, 3>;

enum class CameraModelType { kPinhole, kFisheye };

class CameraModel {
 public:
  virtual ~CameraModel() = default;

  virtual CameraModelType type() const = 0;
  // "pinhole" or "fisheye", as in the calibration YAML.
  virtual std::string name() const = 0;
  virtual std::unique_ptr<CameraModel> Clone() const = 0;

  // Pixel of a point in the camera frame, and optionally d(pixel)/d(point). Returns false when
  // the point is behind the camera (pinhole) or beyond the model's valid field of view.
  virtual bool Project(const Eigen::Vector3d& p_in_cam, Vec2* px, Mat23* J = nullptr) const = 0;
  // Unit bearing vector of the ray through a pixel. Returns false outside the model's domain.
  virtual bool Unproject(const Vec2& px, Eigen::Vector3d* bearing) const = 0;

  // Distortion coefficients in OpenCV's order (5 for pinhole, 4 for fisheye).
  virtual Eigen::VectorXd distortion() const = 0;

  int width() const { return width_; }
  int height() const { return height_; }
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  // The 3×3 camera matrix [fx 0 cx; 0 fy cy; 0 0 1].
  Eigen::Matrix3d K() const;

  // The same camera for the image resized to (new_width, new_height): focal lengths scale and
  // the principal point moves with pixel centres (cx' = s (cx + 0.5) - 0.5).
  std::unique_ptr<CameraModel> Resized(int new_width, int new_height) const;
  // The same camera for the sub-image [x0, x0 + w) × [y0, y0 + h).
  std::unique_ptr<CameraModel> Cropped(int x0, int y0, int w, int h) const;

 protected:
  CameraModel(int width, int height, double fx, double fy, double cx, double cy);
  CameraModel(const CameraModel&) = default;

  int width_, height_;
  double fx_, fy_, cx_, cy_;
};

class PinholeCamera : public CameraModel {
 public:
  // dist: k1, k2, p1, p2, k3 (zeros: an ideal pinhole).
  PinholeCamera(int width, int height, double fx, double fy, double cx, double cy,
                const Eigen::Matrix<double, 5, 1>& dist = Eigen::Matrix<double, 5, 1>::Zero());

  CameraModelType type() const override { return CameraModelType::kPinhole; }
  std::string name() const override { return "pinhole"; }
  std::unique_ptr<CameraModel> Clone() const override;
  bool Project(const Eigen::Vector3d& p_in_cam, Vec2* px, Mat23* J = nullptr) const override;
  bool Unproject(const Vec2& px, Eigen::Vector3d* bearing) const override;
  Eigen::VectorXd distortion() const override { return dist_; }
  bool has_distortion() const { return !dist_.isZero(0.0); }

 private:
  // Distorts normalised coordinates m = (x/z, y/z); optional 2×2 Jacobian.
  Vec2 Distort(const Vec2& m, Eigen::Matrix2d* J) const;
  Eigen::Matrix<double, 5, 1> dist_;
};

class FisheyeCamera : public CameraModel {
 public:
  FisheyeCamera(int width, int height, double fx, double fy, double cx, double cy,
                const Eigen::Vector4d& k);

  CameraModelType type() const override { return CameraModelType::kFisheye; }
  std::string name() const override { return "fisheye"; }
  std::unique_ptr<CameraModel> Clone() const override;
  bool Project(const Eigen::Vector3d& p_in_cam, Vec2* px, Mat23* J = nullptr) const override;
  bool Unproject(const Vec2& px, Eigen::Vector3d* bearing) const override;
  Eigen::VectorXd distortion() const override { return k_; }

  // Largest angle from the optical axis (radians) up to which theta_d(theta) increases, capped
  // at 180°: the model is invertible only there.
  double max_theta() const { return max_theta_; }

 private:
  double ThetaD(double theta, double* dtheta_d = nullptr) const;
  Eigen::Vector4d k_;
  double max_theta_;
};

}  // namespace perseus

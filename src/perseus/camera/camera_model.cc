#include "perseus/camera/camera_model.h"

#include <algorithm>
#include <cmath>

#include "perseus/util/check.h"

namespace perseus {

CameraModel::CameraModel(int width, int height, double fx, double fy, double cx, double cy)
    : width_(width), height_(height), fx_(fx), fy_(fy), cx_(cx), cy_(cy) {
  PERSEUS_CHECK_GT(width, 0, "camera: image width");
  PERSEUS_CHECK_GT(height, 0, "camera: image height");
  PERSEUS_CHECK(fx > 0 && fy > 0 && std::isfinite(fx) && std::isfinite(fy),
                "camera: focal lengths must be positive and finite, found fx = {}, fy = {}", fx,
                fy);
  PERSEUS_CHECK(std::isfinite(cx) && std::isfinite(cy), "camera: principal point not finite");
}

Eigen::Matrix3d CameraModel::K() const {
  Eigen::Matrix3d k;
  k << fx_, 0, cx_, 0, fy_, cy_, 0, 0, 1;
  return k;
}

std::unique_ptr<CameraModel> CameraModel::Resized(int new_width, int new_height) const {
  PERSEUS_CHECK(new_width > 0 && new_height > 0, "camera: resize to {}x{}", new_width, new_height);
  const double sx = static_cast<double>(new_width) / width_;
  const double sy = static_cast<double>(new_height) / height_;
  std::unique_ptr<CameraModel> out = Clone();
  out->width_ = new_width;
  out->height_ = new_height;
  out->fx_ = fx_ * sx;
  out->fy_ = fy_ * sy;
  out->cx_ = sx * (cx_ + 0.5) - 0.5;
  out->cy_ = sy * (cy_ + 0.5) - 0.5;
  return out;
}

std::unique_ptr<CameraModel> CameraModel::Cropped(int x0, int y0, int w, int h) const {
  PERSEUS_CHECK(w > 0 && h > 0, "camera: crop to {}x{}", w, h);
  std::unique_ptr<CameraModel> out = Clone();
  out->width_ = w;
  out->height_ = h;
  out->cx_ = cx_ - x0;
  out->cy_ = cy_ - y0;
  return out;
}

// ----------------------------------------------------------------------------- Pinhole

PinholeCamera::PinholeCamera(int width, int height, double fx, double fy, double cx, double cy,
                             const Eigen::Matrix<double, 5, 1>& dist)
    : CameraModel(width, height, fx, fy, cx, cy), dist_(dist) {
  PERSEUS_CHECK(dist.allFinite(), "camera: distortion coefficients not finite");
}

std::unique_ptr<CameraModel> PinholeCamera::Clone() const {
  return std::make_unique<PinholeCamera>(*this);
}

Vec2 PinholeCamera::Distort(const Vec2& m, Eigen::Matrix2d* J) const {
  const double k1 = dist_[0], k2 = dist_[1], p1 = dist_[2], p2 = dist_[3], k3 = dist_[4];
  const double x = m.x(), y = m.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const Vec2 d(x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
               y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y);
  if (J != nullptr) {
    const double dradial_dr2 = k1 + r2 * (2 * k2 + 3 * k3 * r2);
    (*J)(0, 0) = radial + x * dradial_dr2 * 2 * x + 2 * p1 * y + p2 * 6 * x;
    (*J)(0, 1) = x * dradial_dr2 * 2 * y + 2 * p1 * x + p2 * 2 * y;
    (*J)(1, 0) = y * dradial_dr2 * 2 * x + p1 * 2 * x + 2 * p2 * y;
    (*J)(1, 1) = radial + y * dradial_dr2 * 2 * y + p1 * 6 * y + 2 * p2 * x;
  }
  return d;
}

bool PinholeCamera::Project(const Eigen::Vector3d& p, Vec2* px, Mat23* J) const {
  if (p.z() <= 1e-12) return false;
  const double iz = 1.0 / p.z();
  const Vec2 m(p.x() * iz, p.y() * iz);
  Eigen::Matrix2d Jd;
  const Vec2 d = Distort(m, J != nullptr ? &Jd : nullptr);
  *px = Vec2(fx_ * d.x() + cx_, fy_ * d.y() + cy_);
  if (J != nullptr) {
    Mat23 Jm;
    Jm << iz, 0, -m.x() * iz, 0, iz, -m.y() * iz;
    const Eigen::Matrix2d F = Eigen::Vector2d(fx_, fy_).asDiagonal();
    *J = F * Jd * Jm;
  }
  return true;
}

bool PinholeCamera::Unproject(const Vec2& px, Eigen::Vector3d* bearing) const {
  const Vec2 d((px.x() - cx_) / fx_, (px.y() - cy_) / fy_);
  Vec2 m = d;
  if (has_distortion()) {
    // Gauss–Newton on Distort(m) = d, from the undistorted guess.
    for (int it = 0; it < 30; ++it) {
      Eigen::Matrix2d Jd;
      const Vec2 r = Distort(m, &Jd) - d;
      if (r.squaredNorm() < 1e-24) break;
      m -= Jd.partialPivLu().solve(r);
      if (!m.allFinite()) return false;
    }
    if ((Distort(m, nullptr) - d).norm() > 1e-8) return false;
  }
  *bearing = Eigen::Vector3d(m.x(), m.y(), 1.0).normalized();
  return true;
}

// ----------------------------------------------------------------------------- Fisheye

FisheyeCamera::FisheyeCamera(int width, int height, double fx, double fy, double cx, double cy,
                             const Eigen::Vector4d& k)
    : CameraModel(width, height, fx, fy, cx, cy), k_(k) {
  PERSEUS_CHECK(k.allFinite(), "camera: fisheye coefficients not finite");
  // Walk out from the axis until theta_d stops increasing.
  max_theta_ = M_PI;
  for (double t = 1e-3; t <= M_PI; t += 1e-3) {
    double dt;
    ThetaD(t, &dt);
    if (dt <= 0) {
      max_theta_ = t - 1e-3;
      break;
    }
  }
}

std::unique_ptr<CameraModel> FisheyeCamera::Clone() const {
  return std::make_unique<FisheyeCamera>(*this);
}

double FisheyeCamera::ThetaD(double t, double* dtheta_d) const {
  const double t2 = t * t;
  const double poly = 1 + t2 * (k_[0] + t2 * (k_[1] + t2 * (k_[2] + t2 * k_[3])));
  if (dtheta_d != nullptr) {
    *dtheta_d = 1 + t2 * (3 * k_[0] + t2 * (5 * k_[1] + t2 * (7 * k_[2] + t2 * 9 * k_[3])));
  }
  return t * poly;
}

bool FisheyeCamera::Project(const Eigen::Vector3d& p, Vec2* px, Mat23* J) const {
  const double x = p.x(), y = p.y(), z = p.z();
  const double r2 = x * x + y * y;
  const double r = std::sqrt(r2);
  const double theta = std::atan2(r, z);
  if (theta > max_theta_ || (r == 0 && z <= 0)) return false;
  double dtd;
  const double td = ThetaD(theta, &dtd);
  if (r < 1e-9 * std::abs(z)) {
    // On the axis theta_d ≈ r/z: the model is locally a pinhole.
    *px = Vec2(fx_ * x / z + cx_, fy_ * y / z + cy_);
    if (J != nullptr) {
      *J << fx_ / z, 0, -fx_ * x / (z * z), 0, fy_ / z, -fy_ * y / (z * z);
    }
    return true;
  }
  const double g = td / r;  // pixel offset per unit of (x, y)
  *px = Vec2(fx_ * g * x + cx_, fy_ * g * y + cy_);
  if (J != nullptr) {
    const double n2 = r2 + z * z;
    // dtheta/d(x, y, z)
    const Eigen::RowVector3d dtheta(z * x / (r * n2), z * y / (r * n2), -r / n2);
    // dr/d(x, y, z)
    const Eigen::RowVector3d dr(x / r, y / r, 0);
    // dg = (dtd * dtheta * r - td * dr) / r²
    const Eigen::RowVector3d dg = (dtd * dtheta * r - td * dr) / r2;
    Eigen::RowVector3d dxg = x * dg;
    dxg[0] += g;
    Eigen::RowVector3d dyg = y * dg;
    dyg[1] += g;
    J->row(0) = fx_ * dxg;
    J->row(1) = fy_ * dyg;
  }
  return true;
}

bool FisheyeCamera::Unproject(const Vec2& px, Eigen::Vector3d* bearing) const {
  const Vec2 d((px.x() - cx_) / fx_, (px.y() - cy_) / fy_);
  const double td = d.norm();
  if (td < 1e-12) {
    *bearing = Eigen::Vector3d(0, 0, 1);
    return true;
  }
  // theta_d(max_theta) bounds what the lens can image.
  if (td > ThetaD(max_theta_)) return false;
  // Newton on theta_d(theta) = td, monotone on [0, max_theta].
  double theta = std::min(td, max_theta_);
  for (int it = 0; it < 50; ++it) {
    double dtd;
    const double f = ThetaD(theta, &dtd) - td;
    if (std::abs(f) < 1e-14) break;
    theta = std::clamp(theta - f / dtd, 0.0, max_theta_);
  }
  if (std::abs(ThetaD(theta) - td) > 1e-9) return false;
  const double s = std::sin(theta) / td;
  *bearing = Eigen::Vector3d(s * d.x(), s * d.y(), std::cos(theta));
  return true;
}

}  // namespace perseus

#include "perseus/slam/synthetic_scene.h"

#include <algorithm>
#include <cmath>

namespace perseus::slam {

SyntheticScene::SyntheticScene(const SyntheticSceneOptions& options, Rng& rng) : opt_(options) {
  for (int k = 0; k < options.texture_waves; ++k) {
    // Frequencies from 2 to 25 rad per scene unit, amplitude falling with frequency.
    const double f = 2.0 * std::pow(12.0, rng.Uniform());
    const double a = rng.Uniform(0, 2 * M_PI);
    waves_.push_back({f * std::cos(a), f * std::sin(a), rng.Uniform(0, 2 * M_PI),
                      60.0 / std::sqrt(f) / std::sqrt(double(options.texture_waves))});
  }
  hx_ = rng.Uniform(0.8, 1.6);
  hy_ = rng.Uniform(0.8, 1.6);
  hp1_ = rng.Uniform(0, 6);
  hp2_ = rng.Uniform(0, 6);
}

double SyntheticScene::HeightAt(double x, double y) const {
  return opt_.wall_distance + opt_.relief * std::sin(hx_ * x + hp1_) * std::cos(hy_ * y + hp2_);
}

double SyntheticScene::Texture(double x, double y) const {
  double v = 0;
  for (const Wave& w : waves_) v += w.amp * std::sin(w.kx * x + w.ky * y + w.phase);
  return 128.0 + opt_.contrast * v;
}

void SyntheticScene::Render(const PinholeCamera& camera, const SE3& world_from_cam, cv::Mat* bgr,
                            cv::Mat* depth, Rng* rng) const {
  const int W = camera.width(), H = camera.height();
  bgr->create(H, W, CV_8UC3);
  depth->create(H, W, CV_32F);
  const Mat3 R = world_from_cam.rotation_matrix();
  const Vec3 o = world_from_cam.translation();
  for (int v = 0; v < H; ++v) {
    cv::Vec3b* row = bgr->ptr<cv::Vec3b>(v);
    float* drow = depth->ptr<float>(v);
    for (int u = 0; u < W; ++u) {
      const Vec3 ray_cam((u - camera.cx()) / camera.fx(), (v - camera.cy()) / camera.fy(), 1.0);
      const Vec3 d = R * ray_cam;
      // Fixed-point iteration on the ray parameter s: o_z + s d_z = h(o_x + s d_x, o_y + s d_y).
      double s = (opt_.wall_distance - o.z()) / d.z();
      for (int it = 0; it < 30; ++it) {
        const Vec3 p = o + s * d;
        const double s_new = (HeightAt(p.x(), p.y()) - o.z()) / d.z();
        const bool done = std::abs(s_new - s) < 1e-10;
        s = s_new;
        if (done) break;
      }
      const Vec3 p = o + s * d;
      double value = Texture(p.x(), p.y());
      if (rng != nullptr && opt_.noise_sigma > 0) value += rng->Normal(0, opt_.noise_sigma);
      const uchar g = cv::saturate_cast<uchar>(value);
      row[u] =
          cv::Vec3b(g, cv::saturate_cast<uchar>(g * 0.9), cv::saturate_cast<uchar>(g * 0.8 + 30));
      drow[u] = static_cast<float>(s);  // ray_cam has z = 1, so s is the z-depth
    }
  }
}

}  // namespace perseus::slam

#include "perseus/sim/renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "perseus/util/check.h"
#include "perseus/util/random.h"

namespace perseus::sim {
namespace {

// Light power: a wall at 10 mm facing the tip receives irradiance 1.
constexpr double kLightPower = 100.0;

}  // namespace

std::string DifficultyName(Difficulty d) {
  switch (d) {
    case Difficulty::kEasy:
      return "easy";
    case Difficulty::kReal:
      return "real";
    case Difficulty::kHard:
      return "hard";
  }
  return "real";
}

Difficulty ParseDifficulty(const std::string& name) {
  if (name == "easy") return Difficulty::kEasy;
  if (name == "real") return Difficulty::kReal;
  if (name == "hard") return Difficulty::kHard;
  PERSEUS_THROW_INPUT("difficulty: expected 'easy', 'real' or 'hard', found '{}'", name);
}

bool RenderOptions::Check() const {
  PERSEUS_CHECK(texture_contrast >= 0, "render: texture_contrast must be >= 0, found {}",
                texture_contrast);
  PERSEUS_CHECK(specular >= 0 && shininess > 0, "render: specular >= 0 and shininess > 0");
  PERSEUS_CHECK(exposure_percentile > 0 && exposure_percentile < 1,
                "render: exposure_percentile must be in (0, 1), found {}", exposure_percentile);
  PERSEUS_CHECK(exposure_target > 0 && exposure_mean > 0,
                "render: exposure_target and exposure_mean must be > 0");
  PERSEUS_CHECK(vignetting >= 0 && vignetting < 1, "render: vignetting must be in [0, 1)");
  PERSEUS_CHECK(aperture_radius_px >= 0, "render: aperture_radius_px must be >= 0");
  PERSEUS_CHECK(defocus_sigma_px >= 0, "render: defocus_sigma_px must be >= 0");
  PERSEUS_CHECK(black_level >= 0 && black_level < 0.5 && gamma >= 1 && gamma <= 3,
                "render: black_level in [0, 0.5) and gamma in [1, 3]");
  PERSEUS_CHECK(shot_noise >= 0 && read_noise >= 0, "render: noise levels must be >= 0");
  PERSEUS_CHECK(jpeg_quality >= 0 && jpeg_quality <= 100,
                "render: jpeg_quality must be in [0, 100], found {}", jpeg_quality);
  PERSEUS_CHECK(motion_blur_samples >= 1, "render: motion_blur_samples must be >= 1");
  PERSEUS_CHECK(!submerged || water.refractive_index >= 1.0,
                "render: water refractive_index must be >= 1");
  return true;
}

RenderOptions RenderOptionsForDifficulty(Difficulty difficulty) {
  RenderOptions o;
  switch (difficulty) {
    case Difficulty::kEasy:
      o.texture_contrast = 1.6;
      o.specular = 0.35;
      o.shininess = 60;
      o.defocus_sigma_px = 0.6;
      o.shot_noise = 0.0005;
      o.read_noise = 0.002;
      o.jpeg_quality = 0;
      o.vignetting = 0.3;
      o.exposure_target = 0.8;
      break;
    case Difficulty::kReal:
      break;  // the defaults
    case Difficulty::kHard:
      o.texture_contrast = 0.45;
      o.specular = 1.3;
      o.shininess = 25;
      o.defocus_sigma_px = 4.5;
      o.shot_noise = 0.004;
      o.read_noise = 0.008;
      o.jpeg_quality = 40;
      o.vignetting = 0.55;
      o.motion_blur_samples = 3;
      break;
  }
  return o;
}

FisheyeCamera MakeEndoscopeCamera(int width, int height, double fov_deg) {
  PERSEUS_CHECK(width >= 16 && height >= 16 && width <= 8192 && height <= 8192,
                "camera: image size must be between 16 and 8192 px, found {}x{}", width, height);
  PERSEUS_CHECK(fov_deg > 10 && fov_deg < 170, "camera: fov_deg must be in (10, 170), found {}",
                fov_deg);
  const Eigen::Vector4d k(-0.012, 0.0031, -0.0007, 0.00008);
  const double half = 0.5 * fov_deg * M_PI / 180.0;
  const double t2 = half * half;
  const double theta_d = half * (1 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
  const double radius = 0.5 * std::min(width, height) - 1.0;
  const double fx = radius / theta_d;
  const double s = width / 640.0;
  return FisheyeCamera(width, height, fx, fx * 1.0015, 0.5 * (width - 1) + 0.9 * s,
                       0.5 * (height - 1) - 0.6 * s, k);
}

FisheyeCamera EffectiveSubmergedCamera(const FisheyeCamera& air, double n) {
  PERSEUS_CHECK(n >= 1.0, "refractive index must be >= 1, found {}", n);
  // r(θ_w) = fx θ_d(θ_a), sin θ_a = n sin θ_w; fit r = f (θ + k1 θ³ + k2 θ⁵ + k3 θ⁷ + k4 θ⁹).
  const double theta_a_max = std::min(air.max_theta(), 80.0 * M_PI / 180.0);
  const double theta_w_max = std::asin(std::min(1.0, std::sin(theta_a_max) / n));
  Eigen::MatrixXd A(200, 5);
  Eigen::VectorXd b(200);
  for (int i = 0; i < 200; ++i) {
    const double tw = theta_w_max * (i + 1) / 200.0;
    const double ta = std::asin(std::min(1.0, n * std::sin(tw)));
    Vec2 px;
    air.Project(Eigen::Vector3d(std::sin(ta), 0, std::cos(ta)), &px);
    b[i] = (px.x() - air.cx()) / air.fx();
    double p = tw;
    for (int j = 0; j < 5; ++j) {
      A(i, j) = p;
      p *= tw * tw;
    }
  }
  const Eigen::VectorXd c = A.colPivHouseholderQr().solve(b);
  const double f = c[0];
  return FisheyeCamera(air.width(), air.height(), air.fx() * f, air.fy() * f, air.cx(), air.cy(),
                       Eigen::Vector4d(c[1] / f, c[2] / f, c[3] / f, c[4] / f));
}

Renderer::Renderer(const Phantom& phantom, const FisheyeCamera& camera,
                   const RenderOptions& options)
    : camera_(camera),
      options_(options),
      width_(camera.width()),
      height_(camera.height()),
      normals_(phantom.normals),
      wetness_(phantom.wetness),
      triangles_(phantom.triangles),
      labels_(phantom.triangle_labels) {
  options_.Check();
  PERSEUS_REQUIRE(!phantom.triangles.empty(), "empty phantom");
  aperture_px_ = options.aperture_radius_px > 0 ? options.aperture_radius_px
                                                : 0.5 * std::min(width_, height_) - 1.0;
  // Albedo at the requested texture contrast.
  albedo_.resize(phantom.albedo.size());
  const float c = static_cast<float>(options.texture_contrast);
  for (size_t i = 0; i < albedo_.size(); ++i) {
    albedo_[i] = (phantom.albedo_base[i] + c * (phantom.albedo[i] - phantom.albedo_base[i]))
                     .cwiseMax(0.f)
                     .cwiseMin(1.f);
  }
  // Ray table: one bearing per pixel centre, refracted at the flat port when submerged.
  rays_.assign(static_cast<size_t>(width_) * height_, Eigen::Vector3f::Zero());
  vignette_.assign(rays_.size(), 0.f);
  const double n = options.submerged ? options.water.refractive_index : 1.0;
  for (int y = 0; y < height_; ++y) {
    for (int x = 0; x < width_; ++x) {
      const double r = std::hypot(x - camera.cx(), y - camera.cy());
      if (r > aperture_px_) continue;
      Eigen::Vector3d b;
      if (!camera.Unproject(Vec2(x, y), &b)) continue;
      if (n != 1.0) {
        // Snell at a flat port perpendicular to the optical axis.
        const double sin_a = std::hypot(b.x(), b.y());
        const double sin_w = sin_a / n;
        const double scale = sin_a > 1e-12 ? sin_w / sin_a : 0.0;
        b = Eigen::Vector3d(b.x() * scale, b.y() * scale, std::sqrt(1 - sin_w * sin_w));
      }
      const size_t i = static_cast<size_t>(y) * width_ + x;
      rays_[i] = b.normalized().cast<float>();
      const double rr = r / aperture_px_;
      // Vignetting plus a one-pixel soft rim of the aperture.
      vignette_[i] = static_cast<float>((1.0 - options.vignetting * rr * rr * (0.6 + 0.4 * rr)) *
                                        std::clamp(aperture_px_ - r + 0.5, 0.0, 1.0));
    }
  }
  index_ = std::make_unique<SurfaceIndex>(phantom.vertices, phantom.triangles);
  if (options.submerged && options.water.particles > 0) {
    Rng rng(MixSeed(options.scene_seed, 0x9A27));
    Eigen::Vector3f lo = phantom.vertices[0], hi = phantom.vertices[0];
    for (const auto& v : phantom.vertices) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    for (int i = 0; i < options.water.particles; ++i) {
      const Eigen::Vector3f p(static_cast<float>(rng.Uniform(lo.x(), hi.x())),
                              static_cast<float>(rng.Uniform(lo.y(), hi.y())),
                              static_cast<float>(rng.Uniform(lo.z(), hi.z())));
      particles_.push_back(p);
      particle_velocity_.push_back(
          (rng.NormalVector<3>(options.water.particle_speed_mm_s)).cast<float>());
    }
  }
}

Renderer::~Renderer() = default;

void Renderer::Trace(const SE3& ct_from_cam, cv::Mat* radiance, cv::Mat* diffuse, cv::Mat* depth,
                     cv::Mat* labels) const {
  radiance->create(height_, width_, CV_32FC3);
  if (diffuse) diffuse->create(height_, width_, CV_32F);
  if (depth) depth->create(height_, width_, CV_32F);
  if (labels) labels->create(height_, width_, CV_8U);
  const Eigen::Matrix3f R = ct_from_cam.rotation_matrix().cast<float>();
  const Eigen::Vector3f origin = ct_from_cam.translation().cast<float>();
  const RenderOptions& o = options_;
  const Eigen::Vector3f light = o.light_colour.cast<float>();
  const float ks = static_cast<float>(o.specular), shin = static_cast<float>(o.shininess);
  const float sheen = static_cast<float>(o.sheen);
  const float ambient = static_cast<float>(o.ambient);
  const bool water = o.submerged;
  const Eigen::Vector3f att = (2.0 * o.water.attenuation_per_mm).cast<float>();
  const Eigen::Vector3f haze = (o.water.haze * o.water.haze_colour).cast<float>();
  const float haze_d = static_cast<float>(o.water.haze_distance_mm);

  tbb::parallel_for(tbb::blocked_range<int>(0, height_, 2), [&](const tbb::blocked_range<int>& rr) {
    for (int y = rr.begin(); y < rr.end(); ++y) {
      auto* rad = radiance->ptr<cv::Vec3f>(y);
      float* dif = diffuse ? diffuse->ptr<float>(y) : nullptr;
      float* dep = depth ? depth->ptr<float>(y) : nullptr;
      uint8_t* lab = labels ? labels->ptr<uint8_t>(y) : nullptr;
      for (int x0 = 0; x0 < width_; x0 += 8) {
        Eigen::Vector3f dirs[8];
        bool active[8];
        bool any = false;
        for (int k = 0; k < 8; ++k) {
          const int x = x0 + k;
          active[k] = false;
          dirs[k] = Eigen::Vector3f(0, 0, 1);
          if (x >= width_) continue;
          const Eigen::Vector3f& ray = rays_[static_cast<size_t>(y) * width_ + x];
          if (ray.z() == 0.f && ray.x() == 0.f && ray.y() == 0.f) continue;
          dirs[k] = R * ray;
          active[k] = true;
          any = true;
        }
        RayHit hits[8];
        if (any) index_->Intersect8(origin, dirs, active, hits);
        for (int k = 0; k < 8 && x0 + k < width_; ++k) {
          const int x = x0 + k;
          const size_t i = static_cast<size_t>(y) * width_ + x;
          cv::Vec3f out(0, 0, 0);
          float d_lum = 0, z = 0;
          uint8_t label = 0;
          if (active[k] && hits[k].valid) {
            const RayHit& h = hits[k];
            const Eigen::Vector3i& tri = triangles_[h.prim];
            const float w0 = 1.f - h.u - h.v;
            Eigen::Vector3f n =
                (w0 * normals_[tri[0]] + h.u * normals_[tri[1]] + h.v * normals_[tri[2]])
                    .normalized();
            const Eigen::Vector3f a =
                w0 * albedo_[tri[0]] + h.u * albedo_[tri[1]] + h.v * albedo_[tri[2]];
            const float wet =
                w0 * wetness_[tri[0]] + h.u * wetness_[tri[1]] + h.v * wetness_[tri[2]];
            const float cos_t = std::abs(n.dot(dirs[k]));
            const float t = h.t;
            const float irr = static_cast<float>(kLightPower) / (t * t);
            // Light and eye coincide: the half vector is the view direction.
            const float c2 = cos_t * cos_t, c4 = c2 * c2, c8 = c4 * c4;
            const float spec = ks * wet * (std::pow(cos_t, shin) + sheen * c8);
            Eigen::Vector3f diff = a * cos_t;
            Eigen::Vector3f col =
                irr * light.cwiseProduct(diff + Eigen::Vector3f::Constant(spec)) + ambient * a;
            if (water) {
              const Eigen::Vector3f tr(std::exp(-att.x() * t), std::exp(-att.y() * t),
                                       std::exp(-att.z() * t));
              const Eigen::Vector3f scatter = haze * (1.f - std::exp(-t / haze_d));
              col = col.cwiseProduct(tr) + scatter;
              diff = diff.cwiseProduct(tr) + scatter / irr;
            }
            const float v = vignette_[i];
            out = cv::Vec3f(col.z() * v, col.y() * v, col.x() * v);
            d_lum = v * irr * (0.299f * diff.x() + 0.587f * diff.y() + 0.114f * diff.z());
            z = t * rays_[i].z();
            label = labels_[h.prim];
          } else if (active[k] && water) {
            const float v = vignette_[i];
            out = cv::Vec3f(haze.z() * v, haze.y() * v, haze.x() * v);
          }
          rad[x] = out;
          if (dif) dif[x] = d_lum;
          if (dep) dep[x] = z;
          if (lab) lab[x] = label;
        }
      }
    }
  });
}

void Renderer::AddParticles(const SE3& ct_from_cam, double t_s, const cv::Mat& depth,
                            cv::Mat* radiance) const {
  const SE3 cam_from_ct = ct_from_cam.Inverse();
  const double n = options_.water.refractive_index;
  const double r_mm = options_.water.particle_radius_mm;
  for (size_t i = 0; i < particles_.size(); ++i) {
    const Eigen::Vector3d p_ct =
        (particles_[i] + static_cast<float>(t_s) * particle_velocity_[i]).cast<double>();
    const Eigen::Vector3d p = cam_from_ct * p_ct;
    if (p.z() < 0.5 || p.z() > 40) continue;
    // The in-air direction of the refracted ray to the particle.
    const double dist = p.norm();
    const double sin_w = std::hypot(p.x(), p.y()) / dist;
    const double sin_a = std::min(1.0, n * sin_w);
    const double s = sin_w > 1e-12 ? sin_a / sin_w : 0.0;
    const Eigen::Vector3d air(p.x() / dist * s, p.y() / dist * s,
                              std::sqrt(std::max(0.0, 1 - sin_a * sin_a)));
    Vec2 px;
    if (!camera_.Project(air, &px)) continue;
    // Out-of-focus blob: larger and fainter when close.
    const double radius = std::max(0.7, camera_.fx() * r_mm / p.z() * n + 2.5 / p.z());
    const double amp = 0.6 * kLightPower / (dist * dist) * (r_mm * camera_.fx() / p.z()) *
                       (r_mm * camera_.fx() / p.z()) / (radius * radius);
    const int x0 = static_cast<int>(std::floor(px.x() - 2.5 * radius)),
              x1 = static_cast<int>(std::ceil(px.x() + 2.5 * radius));
    const int y0 = static_cast<int>(std::floor(px.y() - 2.5 * radius)),
              y1 = static_cast<int>(std::ceil(px.y() + 2.5 * radius));
    for (int y = std::max(0, y0); y <= std::min(height_ - 1, y1); ++y) {
      for (int x = std::max(0, x0); x <= std::min(width_ - 1, x1); ++x) {
        const size_t k = static_cast<size_t>(y) * width_ + x;
        if (vignette_[k] <= 0) continue;
        const float d = depth.at<float>(y, x);
        if (d > 0 && d < p.z()) continue;  // behind the wall
        const double e2 = (x - px.x()) * (x - px.x()) + (y - px.y()) * (y - px.y());
        const float w = static_cast<float>(amp * std::exp(-0.5 * e2 / (radius * radius)));
        radiance->at<cv::Vec3f>(y, x) += cv::Vec3f(0.8f * w, 0.9f * w, w) * vignette_[k];
      }
    }
  }
}

RenderedFrame Renderer::Render(const SE3& ct_from_cam, uint64_t noise_seed, double t_s,
                               const std::vector<SE3>& shutter_poses) const {
  RenderedFrame f;
  cv::Mat radiance, diffuse;
  Trace(ct_from_cam, &radiance, &diffuse, &f.depth, &f.labels);
  if (!shutter_poses.empty()) {
    for (const SE3& pose : shutter_poses) {
      cv::Mat r;
      Trace(pose, &r, nullptr, nullptr, nullptr);
      radiance += r;
    }
    radiance *= 1.0 / (1.0 + shutter_poses.size());
  }
  if (options_.submerged && !particles_.empty()) AddParticles(ct_from_cam, t_s, f.depth, &radiance);

  // Automatic exposure from the diffuse brightness (highlights are allowed to saturate).
  std::vector<float> samples;
  samples.reserve(static_cast<size_t>(width_) * height_ / 9 + 1);
  for (int y = 1; y < height_; y += 3) {
    const float* d = diffuse.ptr<float>(y);
    for (int x = 1; x < width_; x += 3) {
      if (vignette_[static_cast<size_t>(y) * width_ + x] > 0) samples.push_back(d[x]);
    }
  }
  double gain = 1.0;
  if (!samples.empty()) {
    const size_t k = std::min(samples.size() - 1,
                              static_cast<size_t>(options_.exposure_percentile * samples.size()));
    std::nth_element(samples.begin(), samples.begin() + k, samples.end());
    gain = options_.exposure_target / std::max(1e-6f, samples[k]);
    double mean = 0;
    for (float v : samples) mean += v;
    mean /= samples.size();
    gain = std::min(gain, options_.exposure_mean / std::max(1e-6, mean));
  }
  radiance *= gain;

  // Optics: defocus blur (a real lens blurs before the sensor clips).
  const double sigma = options_.defocus_sigma_px * width_ / 640.0;
  if (sigma > 0.05) cv::GaussianBlur(radiance, radiance, cv::Size(0, 0), sigma);

  // Sensor: shot + read noise, then clipping and the display gamma.
  cv::Mat noise(height_, width_, CV_32FC3);
  cv::RNG rng(MixSeed(noise_seed, 0x5E4503));
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
  const float shot = static_cast<float>(options_.shot_noise);
  const float read2 = static_cast<float>(options_.read_noise * options_.read_noise);
  f.image.create(height_, width_, CV_8UC3);
  // A 4096-entry table of the display transfer over [0, 1].
  std::vector<uint8_t> kGamma(4097);
  for (int i = 0; i <= 4096; ++i) {
    const double v =
        std::max(0.0, (i / 4096.0 - options_.black_level) / (1 - options_.black_level));
    kGamma[i] = static_cast<uint8_t>(std::lround(255.0 * std::pow(v, 1.0 / options_.gamma)));
  }
  tbb::parallel_for(tbb::blocked_range<int>(0, height_, 8), [&](const tbb::blocked_range<int>& rr) {
    for (int y = rr.begin(); y < rr.end(); ++y) {
      const cv::Vec3f* r = radiance.ptr<cv::Vec3f>(y);
      const cv::Vec3f* nz = noise.ptr<cv::Vec3f>(y);
      cv::Vec3b* out = f.image.ptr<cv::Vec3b>(y);
      for (int x = 0; x < width_; ++x) {
        if (vignette_[static_cast<size_t>(y) * width_ + x] <= 0) {
          out[x] = cv::Vec3b(0, 0, 0);
          continue;
        }
        for (int c = 0; c < 3; ++c) {
          const float s = std::max(0.f, r[x][c]);
          const float v = std::clamp(s + std::sqrt(shot * s + read2) * nz[x][c], 0.f, 1.f);
          out[x][c] = kGamma[static_cast<int>(v * 4096.f + 0.5f)];
        }
      }
    }
  });
  if (options_.jpeg_quality > 0) {
    std::vector<uint8_t> buf;
    cv::imencode(".jpg", f.image, buf, {cv::IMWRITE_JPEG_QUALITY, options_.jpeg_quality});
    f.image = cv::imdecode(buf, cv::IMREAD_COLOR);
    // Compression rings must not leak into the black border.
    for (int y = 0; y < height_; ++y) {
      cv::Vec3b* out = f.image.ptr<cv::Vec3b>(y);
      for (int x = 0; x < width_; ++x) {
        if (vignette_[static_cast<size_t>(y) * width_ + x] <= 0) out[x] = cv::Vec3b(0, 0, 0);
      }
    }
  }
  return f;
}

}  // namespace perseus::sim

// The endoscope renderer: ray casts a phantom through the OpenCV fisheye camera (one ray per
// pixel, from a table built once per camera) with Embree, and shades it like endoscopy: a point
// light at the tip with inverse-square fall-off, Lambertian tissue with wet (saturating) specular
// highlights that move with the camera, vignetting and a black circular aperture, defocus and
// optional motion blur, sensor noise and JPEG-like compression. Under water (`submerged`) the
// rays refract at a flat port, colours attenuate with distance, haze and floating particles
// appear.
//
// Ground truth from the same rays, exact up to float rounding:
//   depth  CV_32F, z of the surface point in the camera frame (mm); 0 where no surface is hit
//          or outside the aperture.
//   labels CV_8U, the phantom's label of the hit triangle (0 where nothing is hit).
// The colour image is 8-bit BGR. Rows are rendered in parallel (TBB) but the result does not
// depend on the number of threads: the same inputs give the same bytes.
//
//   sim::Phantom ph = sim::MakeCaoPhantom(7);
//   FisheyeCamera cam = sim::MakeEndoscopeCamera(640, 480);
//   sim::Renderer renderer(ph, cam, sim::RenderOptionsForDifficulty(sim::Difficulty::kReal));
//   sim::RenderedFrame f = renderer.Render(ct_from_cam, /*noise_seed=*/42);
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "perseus/camera/camera_model.h"
#include "perseus/geometry/se3.h"
#include "perseus/sim/phantom.h"
#include "perseus/sim/surface_index.h"

namespace perseus::sim {

enum class Difficulty { kEasy, kReal, kHard };
std::string DifficultyName(Difficulty d);
// "easy" / "real" / "hard"; throws InputError otherwise.
Difficulty ParseDifficulty(const std::string& name);

struct WaterOptions {
  // Refractive index of the water behind the flat port (the in-air calibration no longer fits).
  double refractive_index = 1.333;
  // Attenuation per mm of path (light travels to the surface and back), linear R, G, B: water
  // with some blood and debris absorbs red the most.
  Eigen::Vector3d attenuation_per_mm{0.004, 0.003, 0.0035};
  // Backscatter haze: strength relative to a wall at 10 mm, its colour, and the distance scale
  // over which it builds up (mm).
  double haze = 0.025;
  Eigen::Vector3d haze_colour{0.60, 0.52, 0.42};
  double haze_distance_mm = 40.0;
  // Floating particles around the path (count, radius in mm, drift speed in mm/s).
  int particles = 500;
  double particle_radius_mm = 0.06;
  double particle_speed_mm_s = 0.6;
};

struct RenderOptions {
  // Texture contrast: 1 renders the phantom's albedo, 0 its smooth per-region colour.
  double texture_contrast = 1.0;
  // Wet specular highlight: strength relative to the diffuse albedo and Blinn–Phong exponent;
  // a broad sheen lobe is added at `sheen` times the strength.
  double specular = 0.8;
  double shininess = 40.0;
  double sheen = 0.15;
  // Light colour (linear R, G, B): a warm source.
  Eigen::Vector3d light_colour{1.0, 0.86, 0.74};
  // Ambient light from inter-reflections, relative to a wall at 10 mm.
  double ambient = 0.01;
  // Automatic exposure: the `exposure_percentile` of the diffuse brightness inside the aperture
  // is mapped to `exposure_target` of full scale (highlights above saturate), unless that makes
  // the mean brighter than `exposure_mean` (a wall filling the view).
  double exposure_percentile = 0.95;
  double exposure_target = 0.75;
  double exposure_mean = 0.33;
  // Brightness lost at the rim of the aperture (cos⁴-like vignetting), 0..1.
  double vignetting = 0.45;
  // Radius of the black circular aperture around the principal point (px); 0: half of the
  // smaller image side minus one pixel.
  double aperture_radius_px = 0.0;
  // Gaussian defocus blur (px at 640 px width; scaled with the image width).
  double defocus_sigma_px = 3.2;
  // Display transfer: black level subtracted from the linear signal, then out = v^(1/gamma).
  // A video processor's contrast curve keeps the far lumen dark, as in real endoscopy.
  double black_level = 0.015;
  double gamma = 1.8;
  // Sensor noise on the linear signal: variance = shot * signal + read².
  double shot_noise = 0.0015;
  double read_noise = 0.004;
  // JPEG quality of the compression round trip (0 = none).
  int jpeg_quality = 60;
  // Motion blur: colour averaged over this many poses across the shutter (1 = off).
  int motion_blur_samples = 1;
  bool submerged = false;
  WaterOptions water;
  // Seed of the particle field (submerged).
  uint64_t scene_seed = 1;

  bool Check() const;
};

// Defaults for a difficulty: `real` looks like real bronchoscopy (faint texture, blur, strong
// fall-off, big saturated highlights, JPEG); `easy` is sharp, clean and textured; `hard` is
// harder than real.
RenderOptions RenderOptionsForDifficulty(Difficulty difficulty);

struct RenderedFrame {
  cv::Mat image;   // CV_8UC3 BGR
  cv::Mat depth;   // CV_32F, mm
  cv::Mat labels;  // CV_8U
};

// The endoscope camera of the simulator: an OpenCV fisheye (Kannala–Brandt) camera whose
// image circle of `fov_deg` fills the smaller image side, with mild distortion and a slightly
// off-centre principal point.
FisheyeCamera MakeEndoscopeCamera(int width, int height, double fov_deg = 120.0);

// The fisheye camera that best describes the in-air camera behind a flat port in a medium of
// refractive index n (focal length about n times longer; distortion refitted).
FisheyeCamera EffectiveSubmergedCamera(const FisheyeCamera& air, double refractive_index);

class Renderer {
 public:
  // Copies what it needs from the phantom; builds the BVH and the camera's ray table.
  Renderer(const Phantom& phantom, const FisheyeCamera& camera, const RenderOptions& options);
  ~Renderer();

  // One frame seen from ct_from_cam. `noise_seed` drives the sensor noise; `t_s` moves the
  // particles; `shutter_poses` (optional) are extra poses across the exposure, whose colour is
  // averaged in for motion blur (the ground truth is that of ct_from_cam).
  RenderedFrame Render(const SE3& ct_from_cam, uint64_t noise_seed, double t_s = 0.0,
                       const std::vector<SE3>& shutter_poses = {}) const;

  // Unit ray direction (camera frame) that each pixel sees, row-major; refracted when
  // submerged; zero outside the aperture. p_in_cam = ray * depth / ray.z.
  const std::vector<Eigen::Vector3f>& rays() const { return rays_; }
  Eigen::Vector3f Ray(int x, int y) const { return rays_[static_cast<size_t>(y) * width_ + x]; }
  const SurfaceIndex& surface() const { return *index_; }
  const FisheyeCamera& camera() const { return camera_; }
  const RenderOptions& options() const { return options_; }
  double aperture_radius_px() const { return aperture_px_; }

 private:
  // Linear radiance, depth and labels for one pose (ground truth only when depth != nullptr).
  void Trace(const SE3& ct_from_cam, cv::Mat* radiance, cv::Mat* diffuse, cv::Mat* depth,
             cv::Mat* labels) const;
  void AddParticles(const SE3& ct_from_cam, double t_s, const cv::Mat& depth,
                    cv::Mat* radiance) const;

  FisheyeCamera camera_;
  RenderOptions options_;
  int width_, height_;
  double aperture_px_;
  std::vector<Eigen::Vector3f> rays_;
  std::vector<float> vignette_;  // per pixel, 0 outside the aperture
  std::vector<Eigen::Vector3f> normals_, albedo_;
  std::vector<float> wetness_;
  std::vector<Eigen::Vector3i> triangles_;
  std::vector<uint8_t> labels_;
  std::vector<Eigen::Vector3f> particles_, particle_velocity_;
  std::unique_ptr<SurfaceIndex> index_;
};

}  // namespace perseus::sim

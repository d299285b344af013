// A small textured synthetic scene for SLAM tests and benchmarks (independent of the phantom
// simulator): a smooth height-field wall z = z0 + a·sin(·)cos(·) in the world frame, painted with
// a multi-scale random texture, seen by an ideal pinhole camera looking along +z. Rendering is
// exact ray casting, so depth, poses and correspondences are known exactly.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "perseus/camera/camera_model.h"
#include "perseus/geometry/se3.h"
#include "perseus/util/random.h"

namespace perseus::slam {

struct SyntheticSceneOptions {
  double wall_distance = 3.0;  // z0, scene units
  double relief = 0.25;        // amplitude a of the height field
  int texture_waves = 24;      // random sinusoids in the texture
  double contrast = 1.0;       // 1: sharp texture, smaller: texture-poor
  double noise_sigma = 0.0;    // sensor noise, gray levels
};

class SyntheticScene {
 public:
  SyntheticScene(const SyntheticSceneOptions& options, Rng& rng);

  // BGR image (CV_8UC3) and z-depth in camera (CV_32F, scene units) of the view world_from_cam
  // through an ideal pinhole camera (its distortion is ignored). `rng` adds sensor noise.
  void Render(const PinholeCamera& camera, const SE3& world_from_cam, cv::Mat* bgr, cv::Mat* depth,
              Rng* rng = nullptr) const;

  double HeightAt(double x, double y) const;

 private:
  double Texture(double x, double y) const;
  SyntheticSceneOptions opt_;
  struct Wave {
    double kx, ky, phase, amp;
  };
  std::vector<Wave> waves_;
  double hx_, hy_, hp1_, hp2_;
};

}  // namespace perseus::slam

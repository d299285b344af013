// Dense bundle adjustment over keyframes (DESIGN §6): keyframe poses `world_from_cam` (SE3) and
// one inverse depth per grid pixel are optimised jointly against dense correspondences.
//
// For an edge i→j and grid pixel p of keyframe i with normalised ray p̄ = ((u-cx)/fx, (v-cy)/fy, 1),
// let (R, t) = cam_j_from_cam_i = world_from_cam_j⁻¹ · world_from_cam_i. Then
//     X = R p̄ + ρ t        (the point in camera j divided by its depth in camera i)
//     r = target − π(X),   π(X) = (fx X/Z + cx, fy Y/Z + cy)  (grid pixels)
// with per-axis weights w = confidence_scale · (wx, wy); a pixel with X_z < min_point_depth_ratio
// contributes nothing. Cost: Σ wx rx² + wy ry² (+ α (ρ − ρ_prior)² where a depth prior is given,
// + β ‖t − t_prior‖² where a keyframe has a position prior).
//
// Gauss–Newton with Levenberg damping. Pose perturbations are on the left, T' = Exp(δ) T with
// δ = (rho, phi) (perseus/geometry/se3.h). The Hessian has 6×6 pose blocks and one diagonal entry
// per inverse depth; the depths are eliminated by the Schur complement, the reduced pose system is
// solved with Eigen's Cholesky (LDLT), the depths are back-substituted, poses are retracted on SE3
// and inverse depths clamped to ≥ min_inverse_depth. Fixed poses (the gauge) are not variables.
//
// Data layout for a 2-core CPU: per-edge, per-pixel Jacobian products are written into
// preallocated float arrays (no per-pixel allocation), edges are linearised in parallel (TBB) and
// summed in a fixed order, so results are identical for any thread count.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "perseus/geometry/se3.h"

namespace perseus::slam {

// Pinhole intrinsics of the depth grid (the SLAM input camera scaled by 1/stride), in grid pixels.
struct GridCamera {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;

  int size() const { return width * height; }
  // The grid of an input camera: stride s maps input pixel centres to grid pixel centres
  // (c' = (c + 0.5) / s − 0.5), as CameraModel::Resized does.
  static GridCamera FromInput(int input_width, int input_height, double fx, double fy, double cx,
                              double cy, int stride);
  bool Check() const { return width > 0 && height > 0 && fx > 0 && fy > 0; }
};

struct DenseBAOptions {
  // Gauss–Newton iterations per call (DROID runs 2 per correspondence update).
  int iterations = 2;
  // Multiplicative Levenberg damping on the pose-system diagonal and the depth diagonal
  // (DROID frontend 1e-4, backend 1e-5).
  double lambda = 1e-4;
  // Added to the reduced pose-system diagonal (DROID frontend 0.1, backend 0.01).
  double pose_diagonal = 0.1;
  // Constant damping of every inverse depth where no prior is given (DROID learns it; a small
  // constant works).
  double depth_damping = 1e-5;
  // Confidence in [0, 1] is multiplied by this inside BA (DROID's 0.001).
  double confidence_scale = 1e-3;
  // Pixels whose point lies at less than this fraction of its depth in camera i are dropped.
  double min_point_depth_ratio = 0.25;
  // Inverse depth is clamped to at least this after every update.
  double min_inverse_depth = 1e-3;
  // Weight α of the depth-prior term α w (ρ − ρ_prior)² (RGB-D mode), at normalised scale.
  double prior_weight = 0.05;
  // How the prior's weight w varies over a keyframe: w = (ρ̄ / ρ_prior)^γ with ρ̄ the median of
  // the keyframe's prior inverse depth, clamped to [1, 16]. γ = 0: one weight for every pixel
  // (an error constant in inverse depth, as of a stereo disparity). γ = 2: pixels deeper than
  // the median are held as firmly, relative to their depth, as those at the median, as suits a
  // learned model's (or any) error in proportion to the depth: with one weight a 10% error costs
  // four times less at twice the median depth, where the flow has the least parallax to say
  // anything. Nearer pixels keep α (the flow has parallax there; weakening them made the near
  // depth worse, slam/README.md).
  double prior_relative_exponent = 0.0;
  // Huber threshold on each residual axis, grid pixels (0 = plain least squares).
  double huber_px = 0.0;
  // Weight of each photometric residual (per gray level², before confidence_scale) and its Huber
  // threshold (gray levels).
  double photometric_weight = 1e-3;
  double photometric_huber = 8.0;
  // When true, a step that raises the cost is rejected and lambda is multiplied by 10 (and
  // divided by 10 after an accepted step). DROID's fixed damping is `false` (cheaper).
  bool adaptive_damping = false;
  // Run edges in parallel with TBB (results do not depend on it).
  bool parallel = true;

  bool Check() const;
};

// A keyframe's variables as seen by BA (non-owning views into the keyframe store).
struct BAKeyframe {
  SE3* world_from_cam = nullptr;
  float* inv_depth = nullptr;              // grid size, row-major
  const float* inv_depth_prior = nullptr;  // grid size or null; entries ≤ 0 mean "no prior"
  bool fixed = false;                      // pose held constant (gauge); depths still move
  bool fixed_depth = false;                // inverse depths held constant (motion-only BA)
  // Optional prior on the camera's position (the translation of world_from_cam), e.g. a robot's
  // measurement carried into the SLAM frame: cost position_weight · ‖t − position_prior‖².
  const Vec3* position_prior = nullptr;
  double position_weight = 0;
};

// An edge i→j: for each grid pixel of i, the target position in j (grid pixels) and per-axis
// confidence in [0, 1]. Confidence 0 (or a non-finite target) removes the pixel.
// A keyframe's image for the dense direct photometric term, at a working resolution of
// `stride` pixels per grid pixel: intensities with their local mean removed (robust to the light's
// fall-off and to per-frame brightness), their gradients, and the pixels used as residuals
// (those with enough gradient), each tied to the grid cell whose inverse depth it uses.
struct PhotometricImage {
  GridCamera camera;         // intrinsics at the working resolution
  int stride = 4;            // working pixels per grid pixel
  std::vector<float> value;  // width × height, row-major
  std::vector<float> grad_x, grad_y;
  struct Pixel {
    float x, y, value;
    int cell;
  };
  std::vector<Pixel> pixels;  // residual pixels of this image as a source
};

struct BAEdge {
  int i = 0;
  int j = 0;
  const Eigen::Vector2f* target = nullptr;  // grid size; null: no correspondence term
  const Eigen::Vector2f* weight = nullptr;  // grid size
  // Optional photometric term: pixels of i compared with j's image at their projection,
  // r = value_i(x) − value_j(π(x)).
  const PhotometricImage* photo_i = nullptr;
  const PhotometricImage* photo_j = nullptr;
};

struct DenseBASummary {
  int iterations = 0;
  double initial_cost = 0;  // weighted squared residual (incl. prior), before the first step
  double final_cost = 0;    // after the last step
  int valid_residuals = 0;  // pixels with X_z above the threshold and non-zero weight, last pass
  int total_residuals = 0;
  double linearize_ms = 0, schur_ms = 0, solve_ms = 0;
  bool solver_ok = true;  // false if the reduced system was not positive definite
};

// The projection of grid pixel (u, v) with inverse depth rho through cam_j_from_cam_i and its
// Jacobians: d(pi)/d(delta_i) (left perturbation of world_from_cam_i; d/d(delta_j) is its
// negative), d(pi)/d(rho). Returns false where X_z < min_ratio (and then leaves outputs unset).
// Exposed for tests; world_from_cam_j_inv is world_from_cam_j⁻¹.
struct ProjectionJacobians {
  Eigen::Vector2d pi;
  Eigen::Matrix<double, 2, 6> d_pose_i;
  Eigen::Vector2d d_rho;
  double z = 0;
};
bool ProjectGridPixel(const GridCamera& cam, const SE3& world_from_cam_i,
                      const SE3& world_from_cam_j, double u, double v, double rho, double min_ratio,
                      ProjectionJacobians* out);

// The weighted cost of the current state (same terms as the optimiser).
double DenseBACost(const GridCamera& cam, const std::vector<BAKeyframe>& keyframes,
                   const std::vector<BAEdge>& edges, const DenseBAOptions& options,
                   int* valid_residuals = nullptr);

// Runs options.iterations Gauss–Newton steps in place.
DenseBASummary RunDenseBA(const GridCamera& cam, const std::vector<BAKeyframe>& keyframes,
                          const std::vector<BAEdge>& edges, const DenseBAOptions& options);

// For tests: the full (poses + depths) damped normal equations of the current state, with the
// same damping as RunDenseBA, and the step RunDenseBA's Schur solve computes for them. Variables
// are ordered: free poses (6 each, keyframe order), then every depth of every keyframe.
struct DenseBALinearSystem {
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  Eigen::VectorXd schur_step;
};
DenseBALinearSystem BuildDenseBALinearSystem(const GridCamera& cam,
                                             const std::vector<BAKeyframe>& keyframes,
                                             const std::vector<BAEdge>& edges,
                                             const DenseBAOptions& options);

}  // namespace perseus::slam

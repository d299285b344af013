#include "perseus/slam/correspondence.h"

#include <cmath>
#include <limits>

#include <tbb/parallel_invoke.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "perseus/util/check.h"

namespace perseus::slam {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// The grid camera scaled to the working resolution (s working pixels per grid pixel).
struct WorkCamera {
  int width, height;
  double fx, fy, cx, cy;
};
WorkCamera MakeWorkCamera(const GridCamera& g, int s) {
  return {g.width * s, g.height * s,           g.fx * s,
          g.fy * s,    (g.cx + 0.5) * s - 0.5, (g.cy + 0.5) * s - 0.5};
}

// g32 (the gray image as CV_32F) / its local mean (masked, so the black surround does not darken
// the rim's mean), × 128, CV_8U; 128 outside `valid` (CV_8U, empty = all valid): the level of
// texture-free tissue, so the edge of the valid region is not an edge for the flow to follow
// (black there pulled the targets near the rim inwards).
cv::Mat GainNormalised(const cv::Mat& g32, const cv::Mat& valid, double sigma) {
  cv::Mat m32(g32.size(), CV_32F, cv::Scalar(1.0f));
  if (!valid.empty()) valid.convertTo(m32, CV_32F, 1.0 / 255.0);
  // The mean is smooth at sigma >= 4: blurred at half resolution (8x fewer operations than at
  // full resolution) and upsampled bilinearly.
  const int q = sigma >= 4 ? 2 : 1;
  const cv::Size small((g32.cols + q - 1) / q, (g32.rows + q - 1) / q);
  cv::Mat num, den;
  cv::resize(g32.mul(m32), num, small, 0, 0, cv::INTER_AREA);
  cv::resize(m32, den, small, 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(num, num, cv::Size(), sigma / q, sigma / q, cv::BORDER_REPLICATE);
  cv::GaussianBlur(den, den, cv::Size(), sigma / q, sigma / q, cv::BORDER_REPLICATE);
  cv::Mat local_mean = num / cv::max(den, 1e-3);
  if (q > 1) cv::resize(local_mean, local_mean, g32.size(), 0, 0, cv::INTER_LINEAR);
  cv::Mat ratio = 128.0f * g32 / cv::max(local_mean, 8.0f);
  ratio.setTo(128.0f, m32 <= 0);
  cv::Mat out;
  ratio.convertTo(out, CV_8U);
  return out;
}

// One OpenCV DIS search at a time, from the flow argument when it holds one (the caller's warm
// start) and from zero otherwise. DIS keeps the last initial flow it was given and offers it as
// a candidate to every later search, also to those given none (OpenCV 4.6: `initial_Ux` is only
// ever overwritten); a search from zero after a warm one therefore gets a fresh instance.
class DisSearch {
 public:
  explicit DisSearch(const CorrespondenceOptions& options) : options_(options) { Reset(); }

  void Calc(const cv::Mat& from, const cv::Mat& to, cv::Mat& flow) {
    const bool warm = flow.size() == from.size() && flow.type() == CV_32FC2;
    if (!warm && holds_initial_flow_) Reset();
    holds_initial_flow_ |= warm;
    dis_->calc(from, to, flow);
  }

 private:
  void Reset() {
    dis_ = cv::DISOpticalFlow::create(options_.dis_preset);
    dis_->setUseMeanNormalization(options_.mean_normalization);
    dis_->setUseSpatialPropagation(true);
    if (options_.dis_finest_scale >= 0) dis_->setFinestScale(options_.dis_finest_scale);
    if (options_.dis_patch_size >= 0) dis_->setPatchSize(options_.dis_patch_size);
    if (options_.dis_patch_stride >= 0) dis_->setPatchStride(options_.dis_patch_stride);
    if (options_.dis_gradient_descent_iterations >= 0)
      dis_->setGradientDescentIterations(options_.dis_gradient_descent_iterations);
    if (options_.dis_variational_iterations >= 0)
      dis_->setVariationalRefinementIterations(options_.dis_variational_iterations);
    holds_initial_flow_ = false;
  }

  CorrespondenceOptions options_;
  cv::Ptr<cv::DISOpticalFlow> dis_;
  bool holds_initial_flow_ = false;
};

class FlowCorrespondence : public CorrespondenceEstimator {
 public:
  FlowCorrespondence(const GridCamera& grid, const CorrespondenceOptions& options)
      : grid_(grid),
        opt_(options),
        work_(MakeWorkCamera(grid, options.work_stride)),
        forward_(options),
        backward_(options) {
    PERSEUS_CHECK(grid.Check(), "correspondence: invalid grid camera");
    PERSEUS_CHECK(options.Check(), "correspondence: invalid options");
    if (options.light_falloff_gamma > 0) {
      linear_.resize(256);
      for (int v = 0; v < 256; ++v)
        linear_[v] = static_cast<float>(std::pow(v / 255.0, options.light_falloff_gamma));
    }
  }

  EdgeMeasurement Estimate(const CorrespondenceFrame& fi, const CorrespondenceFrame& fj,
                           const SE3& world_from_cam_i, const SE3& world_from_cam_j,
                           const float* inv_depth_i, ResidualFlow* warm_start) override {
    const int W = work_.width, H = work_.height, s = opt_.work_stride;
    PERSEUS_CHECK(fi.gray.cols == W && fi.gray.rows == H && fj.gray.cols == W && fj.gray.rows == H,
                  "correspondence: frames are {}x{}, expected {}x{}", fi.gray.cols, fi.gray.rows, W,
                  H);
    // 1. Prediction at the working resolution.
    const cv::Mat rho_grid(grid_.height, grid_.width, CV_32F, const_cast<float*>(inv_depth_i));
    cv::Mat rho;
    cv::resize(rho_grid, rho, cv::Size(W, H), 0, 0, cv::INTER_LINEAR);
    const SE3 j_from_i = world_from_cam_j.Inverse() * world_from_cam_i;
    const Eigen::Matrix3f R = j_from_i.rotation_matrix().cast<float>();
    const Eigen::Vector3f t = j_from_i.translation().cast<float>();
    map_x_.create(H, W, CV_32F);
    map_y_.create(H, W, CV_32F);
    map_ok_.create(H, W, CV_32F);
    // With light_falloff_gamma: the squared distances of each pixel's point from i and from j.
    const bool falloff = opt_.light_falloff_gamma > 0;
    if (falloff) {
      dist2_i_.create(H, W, CV_32F);
      dist2_j_.create(H, W, CV_32F);
    }
    for (int y = 0; y < H; ++y) {
      const float* r = rho.ptr<float>(y);
      float* mx = map_x_.ptr<float>(y);
      float* my = map_y_.ptr<float>(y);
      float* ok = map_ok_.ptr<float>(y);
      float* di = falloff ? dist2_i_.ptr<float>(y) : nullptr;
      float* dj = falloff ? dist2_j_.ptr<float>(y) : nullptr;
      for (int x = 0; x < W; ++x) {
        const Eigen::Vector3f pbar((x - work_.cx) / work_.fx, (y - work_.cy) / work_.fy, 1.0f);
        const Eigen::Vector3f X = R * pbar + r[x] * t;
        if (falloff) {
          const float r2 = std::max(r[x], 1e-6f) * std::max(r[x], 1e-6f);
          di[x] = pbar.squaredNorm() / r2;
          dj[x] = X.squaredNorm() / r2;
        }
        if (X.z() < 0.25f) {
          mx[x] = my[x] = -1e4f;
          ok[x] = 0;
          continue;
        }
        mx[x] = static_cast<float>(work_.fx * X.x() / X.z() + work_.cx);
        my[x] = static_cast<float>(work_.fy * X.y() / X.z() + work_.cy);
        ok[x] = 1;
      }
    }
    // 2. Warp j into i's view.
    cv::remap(fj.gray, warped_, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    // The flow runs on `flow` images (MakeCorrespondenceFrame): gray itself unless normalised.
    PERSEUS_CHECK(!fi.flow.empty() && !fj.flow.empty(),
                  "correspondence: frames without a flow image (use MakeCorrespondenceFrame)");
    const bool normalised = fj.flow.data != fj.gray.data;
    cv::Mat flow_i = fi.flow, flow_j;
    if (normalised && opt_.light_falloff_gamma > 0) {
      UndoLightFalloff(fi, &flow_i, &flow_j);
    } else if (normalised) {
      cv::remap(fj.flow, warped_flow_, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
      flow_j = warped_flow_;
    } else {
      flow_j = warped_;
    }
    // 3. Residual flow: gray_i(x) ≈ warped(x + f(x)). OpenCV's DIS takes a flow argument of the
    // right size as its initial guess: the caller's warm start, else released buffers (which
    // would otherwise still hold the previous edge's flow) so the search starts from zero.
    if (warm_start == nullptr) {
      own_.Clear();
      warm_start = &own_;
    }
    cv::Mat& flow = warm_start->forward;
    cv::Mat& back = warm_start->backward;
    // The two searches are independent: side by side on their own instances (each also splits
    // its image into stripes, but a 192² DIS gains only 1.6× from two cores by itself).
    if (opt_.forward_backward) {
      tbb::parallel_invoke([&] { forward_.Calc(flow_i, flow_j, flow); },
                           [&] { backward_.Calc(flow_j, flow_i, back); });
    } else {
      forward_.Calc(flow_i, flow_j, flow);
    }
    // 4. Compose: sample the prediction at x + f.
    pos_x_.create(H, W, CV_32F);
    pos_y_.create(H, W, CV_32F);
    for (int y = 0; y < H; ++y) {
      const cv::Vec2f* f = flow.ptr<cv::Vec2f>(y);
      float* px = pos_x_.ptr<float>(y);
      float* py = pos_y_.ptr<float>(y);
      for (int x = 0; x < W; ++x) {
        px[x] = x + f[x][0];
        py[x] = y + f[x][1];
      }
    }
    cv::remap(map_x_, tx_, pos_x_, pos_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, -1e4);
    cv::remap(map_y_, ty_, pos_x_, pos_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, -1e4);
    cv::remap(map_ok_, tok_, pos_x_, pos_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    if (opt_.forward_backward)
      cv::remap(back, back_at_, pos_x_, pos_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                cv::Scalar(1e4, 1e4));
    // Photometric agreement on local-mean-removed intensities.
    cv::Mat warped_f;
    warped_.convertTo(warped_f, CV_32F);
    cv::Mat warped_mean;
    cv::blur(warped_f, warped_mean, cv::Size(opt_.local_mean_window, opt_.local_mean_window));
    cv::Mat warped_local = warped_f - warped_mean;
    cv::remap(warped_local, local_at_, pos_x_, pos_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    cv::remap(warped_, gray_at_, pos_x_, pos_y_, cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);

    // Per-pixel confidence, then grid cells.
    EdgeMeasurement m;
    const int n = grid_.size();
    m.target.assign(n, Eigen::Vector2f(kNaN, kNaN));
    m.weight.assign(n, Eigen::Vector2f::Zero());
    const float inv_sigma2 =
        static_cast<float>(1.0 / (opt_.photometric_sigma * opt_.photometric_sigma));
    const float fb2 = static_cast<float>(opt_.fb_threshold_px * opt_.fb_threshold_px);
    const float lo = static_cast<float>(opt_.border_px);
    const float hix = W - 1 - lo, hiy = H - 1 - lo;
    std::vector<double> sw(n, 0.0), sx(n, 0.0), sy(n, 0.0);
    for (int y = 0; y < H; ++y) {
      const uchar* gi = fi.gray.ptr<uchar>(y);
      const uchar* vi = fi.valid.empty() ? nullptr : fi.valid.ptr<uchar>(y);
      const float* li = fi.local.ptr<float>(y);
      const float* X = tx_.ptr<float>(y);
      const float* Y = ty_.ptr<float>(y);
      const float* ok = tok_.ptr<float>(y);
      const float* lj = local_at_.ptr<float>(y);
      const uchar* gj = gray_at_.ptr<uchar>(y);
      const cv::Vec2f* f = flow.ptr<cv::Vec2f>(y);
      const cv::Vec2f* b = opt_.forward_backward ? back_at_.ptr<cv::Vec2f>(y) : nullptr;
      for (int x = 0; x < W; ++x) {
        if (vi != nullptr && vi[x] == 0) continue;
        if (ok[x] < 0.999f) continue;
        if (gi[x] >= opt_.specular_threshold || gj[x] >= opt_.specular_threshold) continue;
        if (!(X[x] >= lo && X[x] <= hix && Y[x] >= lo && Y[x] <= hiy)) continue;
        if (!fj.valid.empty()) {
          const int xj = static_cast<int>(X[x] + 0.5f), yj = static_cast<int>(Y[x] + 0.5f);
          if (fj.valid.at<uchar>(yj, xj) == 0) continue;
        }
        if (b != nullptr) {
          const float ex = f[x][0] + b[x][0], ey = f[x][1] + b[x][1];
          if (ex * ex + ey * ey > fb2) continue;
        }
        const float d = li[x] - lj[x];
        const float w = std::exp(-d * d * inv_sigma2);
        const int cell = (y / s) * grid_.width + (x / s);
        if (opt_.cell_mean_correction) {
          // What the flow corrects: the measured target minus this pixel's own prediction.
          if (map_ok_.at<float>(y, x) < 0.999f) continue;
          sx[cell] += w * (X[x] - map_x_.at<float>(y, x));
          sy[cell] += w * (Y[x] - map_y_.at<float>(y, x));
        } else {
          sx[cell] += w * X[x];
          sy[cell] += w * Y[x];
        }
        sw[cell] += w;
      }
    }
    const double cell_area = s * s;
    int confident = 0;
    for (int p = 0; p < n; ++p) {
      if (sw[p] <= 0) continue;
      if (opt_.cell_mean_correction) {
        // The cell centre's own prediction (what BA projects) plus the mean correction.
        const int u = p % grid_.width, v = p / grid_.width;
        const Eigen::Vector3f pbar(static_cast<float>((u - grid_.cx) / grid_.fx),
                                   static_cast<float>((v - grid_.cy) / grid_.fy), 1.0f);
        const Eigen::Vector3f Xc = R * pbar + inv_depth_i[p] * t;
        if (Xc.z() < 0.25f) continue;
        m.target[p] = Eigen::Vector2f(
            static_cast<float>(grid_.fx * Xc.x() / Xc.z() + grid_.cx + sx[p] / sw[p] / s),
            static_cast<float>(grid_.fy * Xc.y() / Xc.z() + grid_.cy + sy[p] / sw[p] / s));
      } else {
        const double gx = sx[p] / sw[p], gy = sy[p] / sw[p];
        m.target[p] = Eigen::Vector2f(static_cast<float>((gx + 0.5) / s - 0.5),
                                      static_cast<float>((gy + 0.5) / s - 0.5));
      }
      const double c = sw[p] / cell_area;
      const double ax = fi.grad_x2.at<float>(p), ay = fi.grad_y2.at<float>(p);
      m.weight[p] = Eigen::Vector2f(static_cast<float>(c * ax / (ax + opt_.gradient_floor)),
                                    static_cast<float>(c * ay / (ay + opt_.gradient_floor)));
      if (c > 0.5) ++confident;
    }
    m.confident_fraction = double(confident) / n;
    return m;
  }

  // The light at the tip falls off with the squared distance: a brightness pattern that moves
  // with the camera and pulls the flow towards zero motion where the tissue's own texture is weak
  // (slam/README.md, "Where the short trajectory comes from"). Undone at the current geometry
  // before the flow: i's gray and warped j's gray are linearised (display gamma), multiplied by
  // the squared distance of each pixel's point from its own camera (dist2_i_, dist2_j_ from the
  // prediction), blurred by light_falloff_blur, re-encoded, and gain-normalised in i's view.
  void UndoLightFalloff(const CorrespondenceFrame& fi, cv::Mat* flow_i, cv::Mat* flow_j) {
    const int W = work_.width, H = work_.height;
    if (opt_.light_falloff_blur > 0) {
      cv::GaussianBlur(dist2_i_, dist2_i_, cv::Size(), opt_.light_falloff_blur);
      cv::GaussianBlur(dist2_j_, dist2_j_, cv::Size(), opt_.light_falloff_blur);
    }
    lit_i_.create(H, W, CV_32F);
    lit_j_.create(H, W, CV_32F);
    for (int y = 0; y < H; ++y) {
      const uchar* gi = fi.gray.ptr<uchar>(y);
      const uchar* gj = warped_.ptr<uchar>(y);
      const float* di = dist2_i_.ptr<float>(y);
      const float* dj = dist2_j_.ptr<float>(y);
      float* li = lit_i_.ptr<float>(y);
      float* lj = lit_j_.ptr<float>(y);
      for (int x = 0; x < W; ++x) {
        li[x] = linear_[gi[x]] * di[x];
        lj[x] = linear_[gj[x]] * dj[x];
      }
    }
    cv::pow(lit_i_, 1.0 / opt_.light_falloff_gamma, lit_i_);
    cv::pow(lit_j_, 1.0 / opt_.light_falloff_gamma, lit_j_);
    const double scale = 128.0 / std::max(1e-6, cv::mean(lit_i_)[0]);
    lit_i_ *= scale;
    lit_j_ *= scale;
    *flow_i = GainNormalised(lit_i_, fi.valid, opt_.flow_normalization_sigma);
    *flow_j = GainNormalised(lit_j_, cv::Mat(), opt_.flow_normalization_sigma);
  }

 private:
  GridCamera grid_;
  CorrespondenceOptions opt_;
  WorkCamera work_;
  DisSearch forward_, backward_;
  // Scratch images reused between edges (no per-edge allocation after the first), except own_:
  // the flows when the caller keeps none, released before every search so DIS starts from zero.
  ResidualFlow own_;
  std::vector<float> linear_;  // display value → linear intensity (light_falloff_gamma)
  cv::Mat dist2_i_, dist2_j_, lit_i_, lit_j_;
  cv::Mat map_x_, map_y_, map_ok_, warped_, warped_flow_, pos_x_, pos_y_, tx_, ty_, tok_, back_at_,
      local_at_, gray_at_;
};

}  // namespace

bool CorrespondenceOptions::Check() const {
  return work_stride >= 1 && dis_preset >= 0 && dis_preset <= 2 && fb_threshold_px > 0 &&
         light_falloff_gamma >= 0 && light_falloff_blur >= 0 && photometric_sigma > 0 &&
         local_mean_window >= 3 && local_mean_window % 2 == 1 && specular_threshold > 0 &&
         border_px >= 0 && gradient_floor > 0 && dark_level >= 0 && dark_level <= 255 &&
         dark_radius >= 0 && dis_finest_scale >= -1 &&
         (dis_patch_size == -1 || dis_patch_size >= 2) &&
         (dis_patch_stride == -1 || dis_patch_stride >= 1) &&
         (dis_gradient_descent_iterations == -1 || dis_gradient_descent_iterations >= 1) &&
         dis_variational_iterations >= -1;
}

CorrespondenceFrame MakeCorrespondenceFrame(const cv::Mat& image, const cv::Mat& valid,
                                            const GridCamera& grid,
                                            const CorrespondenceOptions& options) {
  PERSEUS_CHECK(!image.empty() && (image.type() == CV_8UC3 || image.type() == CV_8UC1),
                "correspondence: image must be CV_8UC3 or CV_8UC1");
  PERSEUS_CHECK(valid.empty() || (valid.size() == image.size() && valid.type() == CV_8U),
                "correspondence: valid mask must be CV_8U of the image size");
  const cv::Size work(grid.width * options.work_stride, grid.height * options.work_stride);
  CorrespondenceFrame f;
  cv::Mat gray;
  if (image.channels() == 3) {
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  } else {
    gray = image;
  }
  if (gray.size() == work) {
    f.gray = gray.clone();
  } else {
    cv::resize(gray, f.gray, work, 0, 0, cv::INTER_AREA);
  }
  if (!valid.empty()) {
    cv::resize(valid, f.valid, work, 0, 0, cv::INTER_NEAREST);
    // One pixel of margin: pixels next to the border mix in the black surround.
    cv::erode(f.valid, f.valid, cv::Mat());
  }
  cv::Mat g32;
  f.gray.convertTo(g32, CV_32F);
  if (options.flow_normalization_sigma > 0) {
    f.flow = GainNormalised(g32, f.valid, options.flow_normalization_sigma);
  } else {
    f.flow = f.gray;
  }
  cv::Mat mean;
  cv::blur(g32, mean, cv::Size(options.local_mean_window, options.local_mean_window));
  f.local = g32 - mean;
  cv::Mat gx, gy;
  cv::Sobel(g32, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);
  cv::Sobel(g32, gy, CV_32F, 0, 1, 3, 1.0 / 8.0);
  cv::resize(gx.mul(gx), f.grad_x2, cv::Size(grid.width, grid.height), 0, 0, cv::INTER_AREA);
  cv::resize(gy.mul(gy), f.grad_y2, cv::Size(grid.width, grid.height), 0, 0, cv::INTER_AREA);
  return f;
}

PhotometricImage MakePhotometricImage(const CorrespondenceFrame& frame, const GridCamera& grid,
                                      const CorrespondenceOptions& options, double min_gradient2,
                                      int step) {
  const int s = options.work_stride;
  const WorkCamera wc = MakeWorkCamera(grid, s);
  PERSEUS_CHECK(frame.local.cols == wc.width && frame.local.rows == wc.height,
                "photometric image: frame is not at the working resolution");
  PhotometricImage img;
  img.camera = {wc.width, wc.height, wc.fx, wc.fy, wc.cx, wc.cy};
  img.stride = s;
  cv::Mat gx, gy;
  cv::Sobel(frame.local, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);
  cv::Sobel(frame.local, gy, CV_32F, 0, 1, 3, 1.0 / 8.0);
  const int n = wc.width * wc.height;
  img.value.assign(frame.local.ptr<float>(), frame.local.ptr<float>() + n);
  img.grad_x.assign(gx.ptr<float>(), gx.ptr<float>() + n);
  img.grad_y.assign(gy.ptr<float>(), gy.ptr<float>() + n);
  // Each pixel's darkest neighbour within dark_radius (only when the dark test is on).
  cv::Mat darkest;
  if (options.dark_level > 0) {
    const int r = options.dark_radius;
    cv::Mat gray = frame.gray.clone();
    if (!frame.valid.empty()) gray.setTo(255, frame.valid == 0);  // the black surround is not dark
    cv::erode(gray, darkest, cv::getStructuringElement(cv::MORPH_RECT, {2 * r + 1, 2 * r + 1}));
  }
  const int margin = 2;
  for (int y = margin; y < wc.height - margin; y += step)
    for (int x = margin; x < wc.width - margin; x += step) {
      const int k = y * wc.width + x;
      if (!frame.valid.empty() && frame.valid.at<uchar>(y, x) == 0) continue;
      if (frame.gray.at<uchar>(y, x) >= options.specular_threshold) continue;
      if (!darkest.empty() && darkest.at<uchar>(y, x) < options.dark_level) continue;
      const double g2 = img.grad_x[k] * img.grad_x[k] + img.grad_y[k] * img.grad_y[k];
      if (g2 < min_gradient2) continue;
      img.pixels.push_back({static_cast<float>(x), static_cast<float>(y), img.value[k],
                            (y / s) * grid.width + (x / s)});
    }
  return img;
}

std::unique_ptr<CorrespondenceEstimator> CreateFlowCorrespondence(
    const GridCamera& grid, const CorrespondenceOptions& options) {
  return std::make_unique<FlowCorrespondence>(grid, options);
}

std::vector<Eigen::Vector2f> PredictTargets(const GridCamera& grid, const SE3& world_from_cam_i,
                                            const SE3& world_from_cam_j, const float* inv_depth_i) {
  std::vector<Eigen::Vector2f> out(grid.size(), Eigen::Vector2f(kNaN, kNaN));
  ProjectionJacobians pj;
  for (int v = 0, p = 0; v < grid.height; ++v)
    for (int u = 0; u < grid.width; ++u, ++p)
      if (ProjectGridPixel(grid, world_from_cam_i, world_from_cam_j, u, v, inv_depth_i[p], 0.25,
                           &pj))
        out[p] = pj.pi.cast<float>();
  return out;
}

double FrameDistance(const GridCamera& grid, const SE3& world_from_cam_i,
                     const SE3& world_from_cam_j, const float* inv_depth_i, double beta,
                     double invalid_distance) {
  const SE3 j_from_i = world_from_cam_j.Inverse() * world_from_cam_i;
  const Mat3 R = j_from_i.rotation_matrix();
  const Vec3 t = j_from_i.translation();
  double full = 0, trans = 0;
  int valid = 0;
  for (int v = 0, p = 0; v < grid.height; ++v) {
    for (int u = 0; u < grid.width; ++u, ++p) {
      const Vec3 pbar((u - grid.cx) / grid.fx, (v - grid.cy) / grid.fy, 1.0);
      const double rho = inv_depth_i[p];
      const Vec3 X = R * pbar + rho * t;
      const Vec3 Xt = pbar + rho * t;
      if (X.z() < 0.25 || Xt.z() < 0.25) continue;
      const Eigen::Vector2d f(grid.fx * X.x() / X.z() + grid.cx - u,
                              grid.fy * X.y() / X.z() + grid.cy - v);
      const Eigen::Vector2d ft(grid.fx * Xt.x() / Xt.z() + grid.cx - u,
                               grid.fy * Xt.y() / Xt.z() + grid.cy - v);
      full += f.norm();
      trans += ft.norm();
      ++valid;
    }
  }
  if (valid < 0.75 * grid.size()) return invalid_distance;
  return (beta * full + (1.0 - beta) * trans) / valid;
}

}  // namespace perseus::slam

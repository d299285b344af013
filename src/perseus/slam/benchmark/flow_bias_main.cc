// perseus_slam_flow_bias: how far the correspondence is biased on a simulated sequence.
//
// Gives the flow the *true* geometry (ground-truth poses, the rendered depth as grid inverse
// depth) for pairs of frames `gap` apart, so that the residual it searches is zero, and reports
// per pair and in total
//   targets  the share of the true displacement the confident targets carry (1 = unbiased),
//   BA       |t| of a motion-only BA at the true depth from those targets over the true |t|,
// and a map of the residual along the true flow over the image (per cent of the flow). This is
// how the short trajectory of slam/README.md was traced to the light moving with the camera.
//
//   perseus_slam_flow_bias DATA [GAP=10] [STEP=20] [key=value ...]
//   (a negative GAP: pairs back in time, the frame later than the one it is matched against)
//   keys: sigma (flow_normalization_sigma), preset (dis_preset), falloff_gamma
//         (light_falloff_gamma, 0 = off), work_stride (working pixels per grid pixel),
//         cell_correction (0/1), border_px, fb_threshold (fb_threshold_px), the DIS overrides
//         finest_scale, patch_size, patch_stride, gd_iterations, variational_iterations,
//         far_mm, far_scale: the cells whose true depth is beyond far_mm are given far_scale times
//         their true inverse depth (a geometry wrong there, as a run's can be in the unlit
//         lumen), and a line per pair says what the flow measures of them: their weight, how far
//         their targets moved from the given geometry's prediction towards the truth, and their
//         error along the true flow (slam/README.md, "The step at the bladder neck"); the table's
//         first motion-only pass then starts from that measurement, the later ones re-measure at
//         the true depth
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "perseus/camera/calibration_io.h"
#include "perseus/camera/preprocessor.h"
#include "perseus/io/trajectory_io.h"
#include "perseus/slam/correspondence.h"
#include "perseus/slam/dense_ba.h"
#include "perseus/util/check.h"

namespace perseus::slam {
namespace {

std::string FrameName(int i, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%06d.%s", i, ext);
  return buf;
}

// Mean inverse depth (1/mm) of each grid cell's valid pixels; 0 where under half are valid.
std::vector<float> GridInverseDepth(const cv::Mat& depth_mm, const GridCamera& grid, int stride) {
  std::vector<float> rho(grid.size(), 0.0f);
  for (int v = 0, p = 0; v < grid.height; ++v)
    for (int u = 0; u < grid.width; ++u, ++p) {
      double sum = 0;
      int n = 0;
      for (int y = v * stride; y < (v + 1) * stride; ++y)
        for (int x = u * stride; x < (u + 1) * stride; ++x) {
          const float d = depth_mm.at<float>(y, x);
          if (d > 0 && std::isfinite(d)) {
            sum += 1.0 / d;
            ++n;
          }
        }
      if (2 * n >= stride * stride) rho[p] = static_cast<float>(sum / n);
    }
  return rho;
}

int Run(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(
        stderr,
        "usage: %s DATA [GAP=10] [STEP=20] [sigma=S] [preset=P] "
        "[falloff_gamma=G] [work_stride=S] [cell_correction=0|1] [border_px=B] [fb_threshold=F] "
        "[finest_scale=L] [patch_size=P] [patch_stride=S] [gd_iterations=N] "
        "[variational_iterations=N] [far_mm=D far_scale=K]\n",
        argv[0]);
    return 2;
  }
  const std::string data = argv[1];
  const int gap = argc > 2 ? std::stoi(argv[2]) : 10;
  const int step = argc > 3 ? std::stoi(argv[3]) : 20;
  CorrespondenceOptions co;
  double far_mm = 0, far_scale = 1;
  std::vector<std::string> far_lines;  // one per pair with far_mm, printed after the table
  for (int a = 4; a < argc; ++a) {
    const std::string kv = argv[a];
    const size_t eq = kv.find('=');
    PERSEUS_CHECK(eq != std::string::npos, "flow_bias: expected key=value, found '{}'", kv);
    const std::string key = kv.substr(0, eq), value = kv.substr(eq + 1);
    if (key == "sigma") {
      co.flow_normalization_sigma = std::stod(value);
    } else if (key == "preset") {
      co.dis_preset = std::stoi(value);
    } else if (key == "falloff_gamma") {
      co.light_falloff_gamma = std::stod(value);
    } else if (key == "border_px") {
      co.border_px = std::stod(value);
    } else if (key == "fb_threshold") {
      co.fb_threshold_px = std::stod(value);
    } else if (key == "work_stride") {
      co.work_stride = std::stoi(value);
    } else if (key == "far_mm") {
      far_mm = std::stod(value);
    } else if (key == "far_scale") {
      far_scale = std::stod(value);
    } else if (key == "finest_scale") {
      co.dis_finest_scale = std::stoi(value);
    } else if (key == "patch_size") {
      co.dis_patch_size = std::stoi(value);
    } else if (key == "patch_stride") {
      co.dis_patch_stride = std::stoi(value);
    } else if (key == "gd_iterations") {
      co.dis_gradient_descent_iterations = std::stoi(value);
    } else if (key == "variational_iterations") {
      co.dis_variational_iterations = std::stoi(value);
    } else if (key == "cell_correction") {
      co.cell_mean_correction = std::stoi(value) != 0;
    } else {
      PERSEUS_THROW_INPUT("flow_bias: unknown key '{}'", key);
    }
  }
  const CameraCalibration calib = ReadCameraCalibration(data + "/camera.yaml");
  PreprocessorOptions po;
  po.circle = DetectEndoscopeCircle(cv::imread(data + "/rgb/" + FrameName(0, "png")));
  const Preprocessor pre(*calib.camera, po);
  const PinholeCamera& cam = pre.output_camera();
  const int stride = 8;
  const GridCamera grid = GridCamera::FromInput(cam.width(), cam.height(), cam.fx(), cam.fy(),
                                                cam.cx(), cam.cy(), stride);
  const Trajectory gt = ReadTum(data + "/poses_gt.tum");
  auto estimator = CreateFlowCorrespondence(grid, co);

  const int blocks = 8, cells_per_block = (grid.width + blocks - 1) / blocks;
  std::vector<double> block_resid(blocks * blocks, 0), block_flow(blocks * blocks, 0);
  double sum_targets = 0, sum_ba = 0;
  int pairs = 0;
  std::printf("| pair | true |t| mm | targets | BA | rotation error ° | confident |\n");
  std::printf("|---|---:|---:|---:|---:|---:|\n");
  const int n = static_cast<int>(gt.size());
  // A negative gap measures the edges back in time (i later than j).
  for (int i = std::max(0, -gap); i + gap < n; i += step) {
    const int j = i + gap;
    const Preprocessor::Frame fi = pre.Process(cv::imread(data + "/rgb/" + FrameName(i, "png")));
    const Preprocessor::Frame fj = pre.Process(cv::imread(data + "/rgb/" + FrameName(j, "png")));
    const cv::Mat depth =
        pre.ProcessDepth(cv::imread(data + "/depth/" + FrameName(i, "tiff"), cv::IMREAD_UNCHANGED));
    PERSEUS_CHECK(!depth.empty(), "flow_bias: no depth/{} in {}", FrameName(i, "tiff"), data);
    const std::vector<float> rho_true = GridInverseDepth(depth, grid, stride);
    std::vector<float> valid_rho;
    for (float r : rho_true)
      if (r > 0) valid_rho.push_back(r);
    if (valid_rho.size() < 16) continue;
    std::nth_element(valid_rho.begin(), valid_rho.begin() + valid_rho.size() / 2, valid_rho.end());
    std::vector<float> rho = rho_true;
    for (float& r : rho)
      if (r <= 0) r = valid_rho[valid_rho.size() / 2];
    const auto is_far = [&](size_t p) { return rho_true[p] > 0 && rho_true[p] * far_mm < 1; };
    std::vector<float> rho_given = rho;
    if (far_mm > 0)
      for (size_t p = 0; p < rho.size(); ++p)
        if (is_far(p)) rho_given[p] = static_cast<float>(far_scale * rho_true[p]);
    const CorrespondenceFrame ci = MakeCorrespondenceFrame(fi.image, fi.valid_mask, grid, co);
    const CorrespondenceFrame cj = MakeCorrespondenceFrame(fj.image, fj.valid_mask, grid, co);
    const SE3 Ti = gt.poses()[i].pose, Tj = gt.poses()[j].pose;
    EdgeMeasurement m = estimator->Estimate(ci, cj, Ti, Tj, rho_given.data());
    const std::vector<Eigen::Vector2f> truth = PredictTargets(grid, Ti, Tj, rho.data());
    std::string far_line;  // with far_mm: what the flow measured of the far cells
    if (far_mm > 0) {
      const std::vector<Eigen::Vector2f> given = PredictTargets(grid, Ti, Tj, rho_given.data());
      double weight = 0, moved = 0, wrong = 0, along = 0, flow = 0;
      int cells = 0, weighted = 0;
      for (size_t p = 0; p < rho.size(); ++p) {
        if (!is_far(p)) continue;
        ++cells;
        if (!m.target[p].allFinite() || !truth[p].allFinite() || !given[p].allFinite()) continue;
        const double w = m.weight[p].mean();
        weight += w;
        if (w > 0.1) ++weighted;
        const Eigen::Vector2d to_truth = (truth[p] - given[p]).cast<double>();
        moved += w * (m.target[p] - given[p]).cast<double>().dot(to_truth);
        wrong += w * to_truth.squaredNorm();
        const Eigen::Vector2f cell(static_cast<float>(p % grid.width),
                                   static_cast<float>(p / grid.width));
        const Eigen::Vector2d d = (truth[p] - cell).cast<double>();
        if (d.norm() > 1e-3) {
          along += w * (m.target[p] - truth[p]).cast<double>().dot(d.normalized());
          flow += w * d.norm();
        }
      }
      far_line = fmt::format("far {}-{}: {} cells, weight {:.1f} ({} over 0.1)", i, j, cells,
                             weight, weighted);
      if (wrong > 0)
        far_line += fmt::format(", moved {:.3f} of the way to the truth", moved / wrong);
      if (flow > 0)
        far_line += fmt::format(", error along the true flow {:+.1f}%", 100 * along / flow);
    }
    double along = 0, norm2 = 0;
    for (int v = 0, p = 0; v < grid.height; ++v)
      for (int u = 0; u < grid.width; ++u, ++p) {
        if (rho_true[p] <= 0 || !truth[p].allFinite() || !m.target[p].allFinite()) continue;
        const Eigen::Vector2d d = (truth[p] - Eigen::Vector2f(u, v)).cast<double>();
        const Eigen::Vector2d r = (m.target[p] - truth[p]).cast<double>();
        if (m.weight[p].minCoeff() >= 0.5) {
          along += (d + r).dot(d);
          norm2 += d.dot(d);
        }
        const double w = m.weight[p].mean(), dn = d.norm();
        if (dn < 1e-3) continue;
        const int b = (v / cells_per_block) * blocks + u / cells_per_block;
        block_resid[b] += w * r.dot(d / dn);
        block_flow[b] += w * dn;
      }
    // Motion-only BA at the true depth, re-measuring between passes as frame tracking does.
    SE3 pose_i = Ti, pose_j = Tj;
    std::vector<float> fixed_rho = rho, unused(grid.size(), 1.0f);
    for (int pass = 0; pass < 4; ++pass) {
      if (pass > 0) m = estimator->Estimate(ci, cj, Ti, pose_j, rho.data());
      const std::vector<BAKeyframe> kfs = {{&pose_i, fixed_rho.data(), nullptr, true, true},
                                           {&pose_j, unused.data(), nullptr, false, true}};
      const std::vector<BAEdge> edges = {{0, 1, m.target.data(), m.weight.data()}};
      DenseBAOptions ba;
      ba.iterations = 4;
      ba.parallel = false;
      RunDenseBA(grid, kfs, edges, ba);
    }
    const SE3 rel = Ti.Inverse() * Tj, est = Ti.Inverse() * pose_j;
    const double t_true = rel.translation().norm();
    if (norm2 <= 0 || t_true < 1e-6) continue;
    const double targets = along / norm2, ba = est.translation().norm() / t_true;
    const double rot = (est.Inverse() * rel).Log().tail<3>().norm() * 180.0 / M_PI;
    std::printf("| %d-%d | %.3f | %.4f | %.4f | %.3f | %.2f |\n", i, j, t_true, targets, ba, rot,
                m.confident_fraction);
    sum_targets += targets;
    sum_ba += ba;
    if (!far_line.empty()) far_lines.push_back(far_line);
    ++pairs;
  }
  PERSEUS_CHECK(pairs > 0, "flow_bias: no pair of frames with depth and motion in {}", data);
  if (!far_lines.empty()) std::printf("\ncells farther than %g mm:\n", far_mm);
  for (const std::string& line : far_lines) std::printf("%s\n", line.c_str());
  std::printf("\nresidual along the true flow, %% of the flow, per %dx%d grid cells:\n",
              cells_per_block, cells_per_block);
  for (int by = 0; by < blocks; ++by) {
    for (int bx = 0; bx < blocks; ++bx) {
      const int b = by * blocks + bx;
      if (block_flow[b] > 0) {
        std::printf(" %+6.2f", 100 * block_resid[b] / block_flow[b]);
      } else {
        std::printf("      .");
      }
    }
    std::printf("\n");
  }
  std::printf("\n%d pairs: targets %.4f, BA translation %.4f of the true motion (1 = unbiased)\n",
              pairs, sum_targets / pairs, sum_ba / pairs);
  return 0;
}

}  // namespace
}  // namespace perseus::slam

int main(int argc, char** argv) {
  try {
    return perseus::slam::Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}

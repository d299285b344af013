// perseus run --input SRC --camera camera.yaml --mode rgb|rgbd [--depth DIR] --out DIR
//
// Runs the dense SLAM over a recorded sequence and writes into DIR:
//   trajectory.tum        world_from_cam of every tracked frame (TUM: t_s tx ty tz qx qy qz qw);
//                         millimetres in rgbd mode, SLAM units (mean inverse depth 1) in rgb mode
//   keyframes.json        the keyframes: unit, grid intrinsics (fx fy cx cy, grid pixels, pixel
//                         centres as in OpenCV), the SLAM input intrinsics, and per keyframe its
//                         index, frame index, t_ns, segment, pose (tx ty tz qx qy qz qw) and the
//                         files below
//   keyframes/NNNNNN_inv_depth.tiff   CV_32F grid inverse depth (1 / unit), row-major
//   keyframes/NNNNNN.png              the SLAM input image of the keyframe
//   map.ply               coloured point cloud back-projected from the keyframes (unlabelled)
//   frames.csv            per frame: t_ns, status (ok/lost), keyframe, time_ms, flow, reason
//
// SRC is a dataset folder (rgb/ with images, optional timestamps.txt with one t_ns per line), a
// folder of images, or a video file. Depth maps (--depth, rgbd mode) are CV_32F TIFF in mm or
// 16-bit PNG (× --depth-scale mm), in the raw camera's geometry, matched to frames by order.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "commands.h"
#include "perseus/camera/calibration_io.h"
#include "perseus/camera/preprocessor.h"
#include "perseus/io/trajectory_io.h"
#include "perseus/mapping/segmented_map.h"
#include "perseus/slam/slam.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/logging.h"
#include "perseus/util/progress.h"
#include "perseus/util/random.h"

namespace perseus::cli {
namespace {

namespace fs = std::filesystem;

struct RunArgs {
  std::string input, camera, mode = "rgb", depth, out;
  double depth_scale = 1.0;
  int size = 384;
  int max_frames = 0;
  bool threaded = false;
  bool no_global_ba = false;
  double photometric = 0.0;
  int window = 0;
  // Testing the RGB-D mode without learned depth: corrupt the given depth with smooth relative
  // noise and a global scale factor; evaluate keyframe depth against a ground-truth folder.
  double prior_noise = 0.0;
  double prior_scale = 1.0;
  uint64_t seed = 1;
  std::string eval_depth;
};

cv::Mat ReadDepthMm(const std::string& path, double scale) {
  cv::Mat d = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (d.empty()) PERSEUS_THROW_INPUT("run: {}: cannot read depth map", path);
  if (d.type() == CV_16U) {
    d.convertTo(d, CV_32F, scale);
  } else if (d.type() == CV_32F) {
    if (scale != 1.0) d *= scale;
  } else {
    PERSEUS_THROW_INPUT("run: {}: depth must be CV_32F TIFF (mm) or 16-bit PNG, found type {}",
                        path, d.type());
  }
  return d;
}

// Smooth relative noise: a coarse Gaussian field (8×8 over the image) upsampled bilinearly.
cv::Mat CorruptDepth(const cv::Mat& depth, double sigma, double scale, Rng& rng) {
  cv::Mat coarse(8, 8, CV_32F);
  for (int i = 0; i < 64; ++i) coarse.at<float>(i) = static_cast<float>(rng.Normal(0, sigma));
  cv::Mat field;
  cv::resize(coarse, field, depth.size(), 0, 0, cv::INTER_CUBIC);
  cv::Mat out = depth.mul(1.0f + field) * scale;
  out.setTo(0, depth <= 0);
  return out;
}

// Median relative error of the keyframes' grid depth against ground-truth depth maps (raw
// geometry, processed like the frames). In SLAM units the depth is first scaled by the median
// ratio; returns {aligned error, scale applied}.
std::pair<double, double> KeyframeDepthError(const std::vector<slam::KeyframeResult>& kfs,
                                             const std::vector<std::string>& gt_files,
                                             const Preprocessor& pre, int stride, double scale,
                                             bool align) {
  std::vector<double> est, gt;
  for (const auto& kf : kfs) {
    if (kf.frame_index >= static_cast<int>(gt_files.size())) continue;
    const cv::Mat d = pre.ProcessDepth(ReadDepthMm(gt_files[kf.frame_index], scale));
    for (int v = 0; v < kf.inv_depth.rows; ++v)
      for (int u = 0; u < kf.inv_depth.cols; ++u) {
        const float g = d.at<float>(v * stride + stride / 2, u * stride + stride / 2);
        const float r = kf.inv_depth.at<float>(v, u);
        if (g > 0 && std::isfinite(g) && r > 0) {
          est.push_back(1.0 / r);
          gt.push_back(g);
        }
      }
  }
  if (est.empty()) return {std::nan(""), 1.0};
  std::vector<double> ratio(est.size());
  for (size_t k = 0; k < est.size(); ++k) ratio[k] = gt[k] / est[k];
  std::nth_element(ratio.begin(), ratio.begin() + ratio.size() / 2, ratio.end());
  const double s = align ? ratio[ratio.size() / 2] : 1.0;
  std::vector<double> err(est.size());
  for (size_t k = 0; k < est.size(); ++k) err[k] = std::abs(est[k] * s - gt[k]) / gt[k];
  std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
  return {err[err.size() / 2], s};
}

std::vector<std::string> ListImages(const std::string& dir) {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::string ext = e.path().extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(c));
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".tif" || ext == ".tiff" ||
        ext == ".bmp")
      files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end(), NaturalLess);
  return files;
}

// Frames of an image folder or a video, with timestamps.
class Frames {
 public:
  explicit Frames(const std::string& src) {
    if (fs::is_directory(src)) {
      const std::string rgb = fs::is_directory(fs::path(src) / "rgb") ? src + "/rgb" : src;
      files_ = ListImages(rgb);
      if (files_.empty()) PERSEUS_THROW_INPUT("run: {}: no images found", rgb);
      const fs::path ts = fs::path(src) / "timestamps.txt";
      if (fs::exists(ts)) {
        std::ifstream in(ts);
        int64_t t;
        while (in >> t) t_ns_.push_back(t);
        if (t_ns_.size() != files_.size())
          PERSEUS_THROW_INPUT("run: {}: {} timestamps, expected one per image ({})", ts.string(),
                              t_ns_.size(), files_.size());
      }
    } else {
      CheckFileExists(src, "run input");
      video_ = std::make_unique<cv::VideoCapture>(src);
      if (!video_->isOpened()) PERSEUS_THROW_INPUT("run: {}: cannot open as a video", src);
      fps_ = video_->get(cv::CAP_PROP_FPS);
      if (!(fps_ > 0)) fps_ = 30.0;
    }
  }
  // False at the end.
  bool Next(cv::Mat* image, int64_t* t_ns) {
    if (video_) {
      if (!video_->read(*image)) return false;
      *t_ns = static_cast<int64_t>(index_++ * 1e9 / fps_);
      return true;
    }
    if (index_ >= files_.size()) return false;
    *image = cv::imread(files_[index_], cv::IMREAD_COLOR);
    if (image->empty()) PERSEUS_THROW_INPUT("run: {}: cannot read image", files_[index_]);
    *t_ns = t_ns_.empty() ? static_cast<int64_t>(index_ * 1e9 / 30.0) : t_ns_[index_];
    ++index_;
    return true;
  }
  size_t count() const { return video_ ? 0 : files_.size(); }

 private:
  std::vector<std::string> files_;
  std::vector<int64_t> t_ns_;
  std::unique_ptr<cv::VideoCapture> video_;
  double fps_ = 30.0;
  size_t index_ = 0;
};

void WriteKeyframes(const std::string& out, const slam::Slam& s,
                    const std::vector<slam::KeyframeResult>& kfs, const PinholeCamera& cam) {
  const std::string dir = out + "/keyframes";
  EnsureWritableDirectory(dir);
  nlohmann::json j;
  j["format"] = "perseus-keyframes-1";
  j["unit"] = s.metric() ? "mm" : "slam";
  const slam::GridCamera& g = s.grid();
  j["grid"] = {{"width", g.width}, {"height", g.height}, {"fx", g.fx},
               {"fy", g.fy},       {"cx", g.cx},         {"cy", g.cy}};
  j["camera"] = {{"width", cam.width()}, {"height", cam.height()}, {"fx", cam.fx()},
                 {"fy", cam.fy()},       {"cx", cam.cx()},         {"cy", cam.cy()}};
  j["keyframes"] = nlohmann::json::array();
  for (size_t k = 0; k < kfs.size(); ++k) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06zu", k);
    const std::string depth_file = std::string("keyframes/") + name + "_inv_depth.tiff";
    const std::string image_file = std::string("keyframes/") + name + ".png";
    WriteFileAtomically(out + "/" + depth_file, [&](const std::string& tmp) {
      PERSEUS_CHECK(cv::imwrite(tmp + ".tiff", kfs[k].inv_depth), "cannot write {}", depth_file);
      fs::rename(tmp + ".tiff", tmp);
    });
    WriteFileAtomically(out + "/" + image_file, [&](const std::string& tmp) {
      PERSEUS_CHECK(cv::imwrite(tmp + ".png", kfs[k].image), "cannot write {}", image_file);
      fs::rename(tmp + ".png", tmp);
    });
    const auto tum = ToTum(kfs[k].world_from_cam);
    j["keyframes"].push_back({{"index", k},
                              {"frame_index", kfs[k].frame_index},
                              {"t_ns", kfs[k].t_ns},
                              {"segment", kfs[k].segment},
                              {"world_from_cam", std::vector<double>(tum.data(), tum.data() + 7)},
                              {"inv_depth", depth_file},
                              {"image", image_file}});
  }
  WriteTextFileAtomically(out + "/keyframes.json", j.dump(2) + "\n");
}

void Run(const RunArgs& a) {
  PERSEUS_CHECK(a.mode == "rgb" || a.mode == "rgbd", "run: --mode must be rgb or rgbd");
  if (a.mode == "rgbd" && a.depth.empty())
    PERSEUS_THROW_INPUT("run: --mode rgbd needs --depth DIR");
  const CameraCalibration calib = ReadCameraCalibration(a.camera);
  Frames frames(a.input);
  std::vector<std::string> depth_files;
  if (a.mode == "rgbd") {
    depth_files = ListImages(a.depth);
    if (frames.count() > 0 && depth_files.size() != frames.count())
      PERSEUS_THROW_INPUT("run: {}: {} depth maps for {} frames", a.depth, depth_files.size(),
                          frames.count());
  }
  EnsureWritableDirectory(a.out);

  cv::Mat raw;
  int64_t t_ns = 0;
  if (!frames.Next(&raw, &t_ns)) PERSEUS_THROW_INPUT("run: {}: no frames", a.input);
  PreprocessorOptions po;
  po.output_width = po.output_height = a.size;
  po.circle = DetectEndoscopeCircle(raw);
  const Preprocessor pre(*calib.camera, po);
  slam::SlamOptions so;
  so.threaded = a.threaded;
  so.global_ba = !a.no_global_ba;
  so.photometric_weight = a.photometric;
  if (a.window > 0) so.window = a.window;
  slam::Slam s(pre.output_camera(), so);
  PERSEUS_LOG_INFO("run: {} mode, SLAM input {}x{}, grid {}x{}", a.mode, a.size, a.size,
                   s.grid().width, s.grid().height);
  ProgressReporter progress("slam", static_cast<int64_t>(frames.count()));
  size_t index = 0;
  Rng rng(a.seed);
  do {
    const Preprocessor::Frame f = pre.Process(raw);
    slam::SlamFrame sf;
    sf.image = f.image;
    sf.valid = f.valid_mask;
    sf.t_ns = t_ns;
    if (a.mode == "rgbd") {
      if (index >= depth_files.size())
        PERSEUS_THROW_INPUT("run: {}: fewer depth maps than frames", a.depth);
      cv::Mat d = ReadDepthMm(depth_files[index], a.depth_scale);
      if (a.prior_noise > 0 || a.prior_scale != 1.0)
        d = CorruptDepth(d, a.prior_noise, a.prior_scale, rng);
      sf.depth_mm = pre.ProcessDepth(d);
    }
    s.Track(std::move(sf));
    progress.Increment();
    ++index;
  } while ((a.max_frames <= 0 || static_cast<int>(index) < a.max_frames) &&
           frames.Next(&raw, &t_ns));
  s.Finish();
  progress.Finish();

  WriteTum(a.out + "/trajectory.tum", s.trajectory());
  const std::vector<slam::KeyframeResult> kfs = s.keyframes();
  WriteKeyframes(a.out, s, kfs, pre.output_camera());
  std::vector<mapping::MapKeyframe> mk;
  for (const auto& kf : kfs) {
    mapping::MapKeyframe m;
    m.id = static_cast<uint32_t>(kf.frame_index);
    m.t_ns = kf.t_ns;
    m.world_from_cam = kf.world_from_cam;
    m.camera = pre.output_camera();
    m.image = kf.image;
    m.inv_depth = kf.inv_depth;
    m.valid_mask = kf.valid;
    mk.push_back(std::move(m));
  }
  const mapping::SegmentedMap map = mapping::BuildSegmentedMap(mk, {});
  WritePly(a.out + "/map.ply", map.all);

  std::string csv = "t_ns,status,keyframe,time_ms,flow_px,confident_fraction,reason\n";
  int lost = 0;
  for (const auto& r : s.frame_results()) {
    lost += r.status == slam::TrackingStatus::kLost;
    csv += fmt::format("{},{},{},{:.3f},{:.3f},{:.3f},{}\n", r.t_ns,
                       r.status == slam::TrackingStatus::kOk ? "ok" : "lost", r.keyframe ? 1 : 0,
                       r.time_ms, r.flow_px, r.confident_fraction, r.reason);
  }
  WriteTextFileAtomically(a.out + "/frames.csv", csv);
  const slam::SlamTiming& t = s.timing();
  std::printf("frames %d (lost %d, restarts %d), keyframes %zu, map points %zu\n", t.frames, lost,
              s.num_restarts(), kfs.size(), map.all.size());
  std::printf(
      "frontend %.1f fps (%.1f ms/frame), global BA %.2f s, filler %.2f s, "
      "time per frame after global BA %.1f ms\n",
      t.frames / std::max(t.frontend_s, 1e-9), 1e3 * t.frontend_s / std::max(t.frames, 1),
      t.global_ba_s, t.filler_s,
      1e3 * (t.frontend_s + t.global_ba_s + t.filler_s) / std::max(t.frames, 1));
  if (!a.eval_depth.empty()) {
    const auto gt = ListImages(a.eval_depth);
    const auto [aligned, sc] =
        KeyframeDepthError(kfs, gt, pre, so.stride, a.depth_scale, /*align=*/true);
    std::printf("keyframe depth: median relative error %.2f%% after median scaling (x%.4f)",
                100 * aligned, sc);
    if (s.metric()) {
      const auto [raw_err, one] = KeyframeDepthError(kfs, gt, pre, so.stride, a.depth_scale, false);
      std::printf(", %.2f%% unscaled", 100 * raw_err);
    }
    std::printf("\n");
  }
  std::printf("unit %s; outputs in %s\n", s.metric() ? "mm" : "SLAM (arbitrary scale)",
              a.out.c_str());
}

}  // namespace

void AddRunCommand(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* run =
      app.add_subcommand("run", "Dense SLAM over a sequence: trajectory, keyframes, map");
  run->add_option("--input", args->input, "Dataset folder, image folder or video")->required();
  run->add_option("--camera", args->camera, "Raw camera calibration (OpenCV YAML)")->required();
  run->add_option("--mode", args->mode, "rgb (monocular) or rgbd (with a depth prior)")
      ->check(CLI::IsMember({"rgb", "rgbd"}));
  run->add_option("--depth", args->depth, "Folder of depth maps in the raw geometry (rgbd)");
  run->add_option("--depth-scale", args->depth_scale, "mm per depth unit (16-bit PNG)");
  run->add_option("--out", args->out, "Output folder")->required();
  run->add_option("--size", args->size, "SLAM input size (pixels, multiple of 8)");
  run->add_option("--max-frames", args->max_frames, "Stop after this many frames (0: all)");
  run->add_option("--prior-noise", args->prior_noise,
                  "Corrupt the depth prior with smooth relative noise of this sigma (testing)");
  run->add_option("--prior-scale", args->prior_scale,
                  "Multiply the depth prior by this factor (testing)");
  run->add_option("--seed", args->seed, "Seed of the prior corruption");
  run->add_option("--eval-depth", args->eval_depth,
                  "Ground-truth depth folder: report the keyframe depth error");
  run->add_flag("--threaded", args->threaded, "Run SLAM in its own thread (live input)");
  run->add_option("--photometric", args->photometric,
                  "Weight of the dense photometric BA term (0: flow correspondences only)");
  run->add_option("--window", args->window, "Frontend window in keyframes (0: default)");
  run->add_flag("--no-global-ba", args->no_global_ba, "Skip the global BA at the end");
  run->callback([args] { Run(*args); });
}

}  // namespace perseus::cli

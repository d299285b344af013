#include "perseus/pipeline/pipeline.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "perseus/camera/calibration_io.h"
#include "perseus/eval/keyframe_views_io.h"
#include "perseus/io/dataset.h"
#include "perseus/io/robot_log_io.h"
#include "perseus/io/trajectory_io.h"
#include "perseus/io/transform_io.h"
#include "perseus/mapping/map_picture.h"
#include "perseus/models/depth_estimator.h"
#include "perseus/models/frame_list.h"
#include "perseus/models/model_card.h"
#include "perseus/models/precomputed.h"
#include "perseus/models/segmenter.h"
#include "perseus/pipeline/live_view.h"
#include "perseus/pipeline/report.h"
#include "perseus/registration/registration_picture.h"
#include "perseus/sim/depth_corruption.h"
#include "perseus/util/bounded_queue.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/logging.h"
#include "perseus/util/random.h"
#include "perseus/util/statistics.h"
#include "perseus/util/timer.h"

namespace perseus::pipeline {

namespace fs = std::filesystem;

void PipelineOptions::Validate() const {
  PERSEUS_CHECK(!input.empty(), "run: --input is required");
  PERSEUS_CHECK(!camera_path.empty(), "run: --camera is required");
  PERSEUS_CHECK(!out_dir.empty(), "run: --out is required");
  PERSEUS_CHECK(mode == SlamMode::kRgb || !depth.empty(),
                "run: RGB-D mode needs a depth prior (--depth CARD|DIR)");
  PERSEUS_CHECK(robot_log.empty() == handeye.empty(),
                "run: --robot and --handeye go together (the robot log needs the hand-eye "
                "calibration ee_from_cam to know where the camera is)");
  ValidateSettings();
}

void PipelineOptions::ValidateSettings() const {
  PERSEUS_CHECK(source.Check(), "run: invalid frame source options");
  PERSEUS_CHECK(preprocess.Check(), "run: invalid preprocessing options");
  PERSEUS_CHECK(slam.Check(), "run: invalid SLAM options");
  PERSEUS_CHECK(SlamOptionsFor(SlamMode::kRgb).Check(),
                "run: invalid SLAM options for RGB mode (slam.*_in_rgb_mode)");
  PERSEUS_CHECK(map.Check(), "run: invalid map options");
  PERSEUS_CHECK(MapOptionsFor(SlamMode::kRgb).Check(),
                "run: invalid map options for RGB mode (map.*_in_rgb_mode)");
  PERSEUS_CHECK(live_view_port >= -1 && live_view_port <= 65535,
                "run: --live-view: {} is not a port (0..65535; 0: any free one)", live_view_port);
  PERSEUS_CHECK(viewer.max_points == 0 || viewer.Check(),
                "run: invalid map viewer options (map.viewer_points: 0 or at least 1000)");
  PERSEUS_CHECK(registration.Check(), "run: invalid registration options");
  PERSEUS_CHECK(scale_drift.Check(), "run: invalid scale drift options");
  PERSEUS_CHECK(robot_refinement.robot_noise_mm > 0 &&
                    robot_refinement.smoothing_half_window_s >= 0 && robot_refinement.slam.Check(),
                "run: invalid robot refinement options (registration.robot_refinement_*)");
  PERSEUS_CHECK(model_threads >= 1 && queue_capacity >= 1, "run: invalid thread options");
  PERSEUS_CHECK(prior_noise >= 0 && prior_scale > 0 && prior_holes >= 0 && prior_holes < 1,
                "run: expected --prior-noise ≥ 0, --prior-scale > 0 and --prior-holes in [0, 1), "
                "found {} / {} / {}",
                prior_noise, prior_scale, prior_holes);
}

slam::SlamOptions PipelineOptions::SlamOptionsFor(SlamMode m) const {
  slam::SlamOptions o = slam;
  if (m == SlamMode::kRgb) {
    o.correspondence.cell_mean_correction = slam_in_rgb_mode.cell_mean_correction;
    o.correspondence.border_px = slam_in_rgb_mode.border_px;
  }
  return o;
}

mapping::SegmentedMapOptions PipelineOptions::MapOptionsFor(SlamMode m) const {
  mapping::SegmentedMapOptions o = map;
  if (m == SlamMode::kRgb) {
    o.min_parallax_deg = map_in_rgb_mode.min_parallax_deg;
    o.visibility_neighbours = map_in_rgb_mode.visibility_neighbours;
  }
  return o;
}

namespace {

bool IsModelCard(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  return ext == ".yaml" || ext == ".yml";
}

// The keyframes' grid depth against ground truth (raw geometry, preprocessed like the frames).
struct DepthError {
  double as_is = std::nan("");        // median relative error of the depth as estimated
  double after_scale = std::nan("");  // the same after the median ratio gt / estimate
  double scale = 1.0;                 // that median ratio
};

DepthError KeyframeDepthError(const std::vector<slam::KeyframeResult>& kfs,
                              const std::string& gt_dir, const Preprocessor& pre, int stride) {
  const std::vector<std::string> files = ListImages(gt_dir);
  std::vector<double> est, gt;
  for (const auto& kf : kfs) {
    if (kf.frame_index >= static_cast<int>(files.size())) continue;
    cv::Mat raw = cv::imread(files[kf.frame_index], cv::IMREAD_UNCHANGED);
    PERSEUS_CHECK(!raw.empty() && raw.type() == CV_32F, "run: {}: expected a float TIFF in mm",
                  files[kf.frame_index]);
    const cv::Mat d = pre.ProcessDepth(raw);
    for (int v = 0; v < kf.inv_depth.rows; ++v) {
      for (int u = 0; u < kf.inv_depth.cols; ++u) {
        const float g = d.at<float>(v * stride + stride / 2, u * stride + stride / 2);
        const float r = kf.inv_depth.at<float>(v, u);
        if (g > 0 && std::isfinite(g) && r > 0) {
          est.push_back(1.0 / r);
          gt.push_back(g);
        }
      }
    }
  }
  DepthError out;
  if (est.empty()) return out;
  auto median_error = [&](double s) {
    std::vector<double> err(est.size());
    for (size_t k = 0; k < est.size(); ++k) err[k] = std::abs(est[k] * s - gt[k]) / gt[k];
    return Median(std::move(err));
  };
  std::vector<double> ratio(est.size());
  for (size_t k = 0; k < est.size(); ++k) ratio[k] = gt[k] / est[k];
  out.scale = Median(std::move(ratio));
  out.as_is = median_error(1.0);
  out.after_scale = median_error(out.scale);
  return out;
}

// One frame after capture and preprocessing.
struct PreparedFrame {
  int64_t index = 0;
  int64_t t_ns = 0;
  cv::Mat raw;    // the frame as read (precomputed depth maps are in its geometry)
  cv::Mat image;  // SLAM input (rectified, resized)
  double ms_preprocess = 0;
};

// Replays a recorded video at the rate it was recorded (PipelineOptions::realtime): a frame is
// released no earlier than its timestamp after the first one's, as a live endoscope gives it.
class Pacer {
 public:
  explicit Pacer(bool on) : on_(on) {}
  void Wait(int64_t t_ns) {
    if (!on_) return;
    if (!started_) {
      start_ = Clock::now();
      t0_ = t_ns;
      started_ = true;
    }
    std::this_thread::sleep_until(Due(t_ns));
  }
  // How long after its time a frame is taken up (ms): the pipeline's lag behind the camera.
  double LagMs(int64_t t_ns) const {
    return on_ && started_
               ? std::chrono::duration<double, std::milli>(Clock::now() - Due(t_ns)).count()
               : 0.0;
  }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point Due(int64_t t_ns) const {
    return start_ + std::chrono::nanoseconds(t_ns - t0_);
  }
  bool on_ = false, started_ = false;
  Clock::time_point start_;
  int64_t t0_ = 0;
};

// The input's own name, for titles: "cao" for "data/cao" and "data/cao/", "run.mp4".
std::string InputName(const std::string& input) {
  fs::path path(input);
  if (path.filename().empty()) path = path.parent_path();
  return path.filename().string();
}

struct Stages {
  const PipelineOptions* options;
  const Preprocessor* pre;
  models::DepthEstimator* depth = nullptr;
  bool depth_precomputed = false;
  cv::Size raw_size;

  PreparedFrame Prepare(const Frame& f) const {
    PreparedFrame p;
    p.index = f.index;
    p.t_ns = f.t_ns;
    Stopwatch sw;
    p.image = pre->Process(f.image).image;
    p.ms_preprocess = sw.ElapsedMs();
    if (depth_precomputed) p.raw = f.image;
    return p;
  }

  // The depth prior of a frame at SLAM input size (empty when the model's map is mostly
  // invalid: a model returning nonsense for this frame). SLAM asks only for its keyframes.
  cv::Mat DepthPrior(const PreparedFrame& p, bool* dropped) const {
    const models::FrameRef ref{p.index, p.t_ns};
    cv::Mat depth_mm;
    if (depth_precomputed) {
      // Precomputed maps are in the raw geometry: z-depth is unchanged by rectification, so
      // nearest-neighbour resampling through the same tables keeps prior and pixels aligned.
      depth_mm = pre->ProcessDepth(depth->Estimate(p.raw, ref).depth_mm);
    } else {
      depth_mm = depth->Estimate(p.image, ref).depth_mm;  // the models see what SLAM sees
    }
    const sim::DepthCorruption corruption{options->prior_noise, options->prior_scale,
                                          options->prior_holes};
    if (corruption.Any()) {
      Rng rng(MixSeed(options->prior_seed, static_cast<uint64_t>(p.index)));
      depth_mm = sim::CorruptDepth(depth_mm, corruption, rng);
    }
    const double valid = cv::countNonZero(depth_mm > 0) /
                         std::max(1.0, static_cast<double>(cv::countNonZero(pre->valid_mask())));
    *dropped = valid < 0.2;
    return *dropped ? cv::Mat() : depth_mm;
  }
};

std::string FrameDescription(const PipelineOptions& o) {
  return o.mode == SlamMode::kRgbd ? "RGB-D" : "RGB";
}

void WriteTimingCsv(const std::string& path, const std::vector<std::string>& rows) {
  std::string text = "frame,t_ns,phase,ms\n";
  for (const auto& r : rows) text += r;
  WriteTextFileAtomically(path, text);
}

}  // namespace

RunSummary RunPipeline(const PipelineOptions& options) {
  options.Validate();
  Stopwatch wall;
  RunSummary summary;

  // --- Inputs, all checked before any work.
  const CameraCalibration calib = ReadCameraCalibration(options.camera_path);
  std::unique_ptr<FrameSource> source = CreateFrameSource(options.input, options.source);
  CheckCameraMatchesFrames(*calib.camera, options.camera_path, *source);

  Trajectory robot;
  SE3 ee_from_cam;
  if (!options.robot_log.empty()) {
    robot = ReadRobotLog(options.robot_log);
    ee_from_cam = ReadRigidTransformYaml(options.handeye, "ee_from_cam");
  }

  const models::ModelOptions model_options{options.model_threads};
  std::unique_ptr<models::Segmenter> segmenter;
  bool seg_precomputed = false;
  if (!options.segmentation.empty()) {
    if (IsModelCard(options.segmentation)) {
      segmenter = models::LoadSegmenter(options.segmentation, model_options);
      seg_precomputed = segmenter->card().runtime == models::Runtime::kPrecomputed;
    } else {
      segmenter = models::CreatePrecomputedSegmenter(
          models::PrecomputedFolderCard(options.segmentation, models::Task::kSegmentation, "run"));
      seg_precomputed = true;
    }
  }
  std::unique_ptr<models::DepthEstimator> depth;
  bool depth_precomputed = false;
  // A model card's output is a model's prior, a folder of depth maps a measurement (unless told).
  slam::DepthPriorKind depth_kind = slam::DepthPriorKind::kModel;
  if (options.mode == SlamMode::kRgbd) {
    const bool card = IsModelCard(options.depth);
    depth_kind = options.depth_kind.value_or(card ? slam::DepthPriorKind::kModel
                                                  : slam::DepthPriorKind::kMeasured);
    if (card) {
      depth = models::LoadDepthEstimator(options.depth, model_options);
      depth_precomputed = depth->card().runtime == models::Runtime::kPrecomputed;
      summary.depth_source = depth->card().name;
    } else {
      depth = models::CreatePrecomputedDepthEstimator(models::PrecomputedFolderCard(
          options.depth, models::Task::kDepth, "run", options.depth_png_scale_mm));
      depth_precomputed = true;
      summary.depth_source = options.depth;
    }
  }
  std::vector<mapping::ClassInfo> classes;
  if (segmenter) {
    const auto& cls = segmenter->card().classes;
    for (size_t k = 0; k < cls.size(); ++k) {
      classes.push_back({static_cast<uint8_t>(k), cls[k].name,
                         Color8(cls[k].rgb[0], cls[k].rgb[1], cls[k].rgb[2])});
      summary.class_names.push_back(cls[k].name);
    }
  }

  // Staging folder beside the output: an interrupted run leaves only this behind.
  StagedFolder output(options.out_dir, "run");
  const std::string& staging = output.path();

  // --- Preprocessing: circle from the first frame unless given.
  Frame first;
  PERSEUS_CHECK(source->Next(&first), "run: {} has no frames", options.input);
  PreprocessorOptions pre_options = options.preprocess;
  if (!pre_options.circle.valid() && options.detect_circle) {
    pre_options.circle = DetectEndoscopeCircle(first.image);
    if (pre_options.circle.valid()) {
      PERSEUS_LOG_INFO("endoscope circle: centre ({:.1f}, {:.1f}), radius {:.1f} px",
                       pre_options.circle.cx, pre_options.circle.cy, pre_options.circle.radius);
    }
  }
  const Preprocessor pre(*calib.camera, pre_options);
  // The depth model sees the rectified frames: their focal length, for a model trained with
  // another one (card input.focal_px).
  if (depth && !depth_precomputed) models::SetRectifiedCamera(pre.output_camera(), depth.get());
  Stages stages{&options, &pre, depth.get(), depth_precomputed, first.image.size()};

  slam::SlamOptions slam_options = options.SlamOptionsFor(options.mode);
  slam_options.threaded = false;  // the pipeline provides the threads
  if (depth) {
    slam_options.prior_kind = depth_kind;
    summary.depth_kind = depth_kind == slam::DepthPriorKind::kModel ? "model" : "measured";
    PERSEUS_LOG_INFO("depth prior: {} ({})", options.depth, summary.depth_kind);
  }
  slam::Slam slam(pre.output_camera(), slam_options);

  std::vector<std::string> timing_rows;
  int64_t total = source->num_frames();
  if (total > 0 && options.source.every > 1)
    total = (total + options.source.every - 1) / options.source.every;
  if (options.source.max_frames > 0 && total > 0)
    total = std::min(total, options.source.max_frames);
  ProgressReporter progress("run " + FrameDescription(options), total, options.progress);
  std::map<int64_t, int64_t> frame_t_ns;
  std::map<int64_t, double> depth_ms;  // frames the depth model ran on (inside Track())

  // Each keyframe's label map, segmented once: when the live view first shows the keyframe, or
  // after the stream. The model sees the same rectified keyframe image either way.
  std::map<int, cv::Mat> labels_by_frame;
  auto labels_of = [&](const slam::KeyframeResult& kf) -> const cv::Mat& {
    auto found = labels_by_frame.find(kf.frame_index);
    if (found != labels_by_frame.end()) return found->second;
    Stopwatch sw;
    const models::FrameRef ref{kf.frame_index, kf.t_ns};
    cv::Mat labels;
    if (seg_precomputed) {
      const cv::Mat raw_sized(stages.raw_size, CV_8UC3, cv::Scalar::all(0));
      labels = pre.ProcessLabels(segmenter->Segment(raw_sized, ref).labels);
    } else {
      labels = segmenter->Segment(kf.image, ref).labels;
    }
    double max_label = 0;
    cv::minMaxLoc(labels, nullptr, &max_label);
    PERSEUS_CHECK(max_label < static_cast<double>(classes.size()),
                  "run: the segmentation of frame {} has label {}, but {} names only {} "
                  "classes",
                  kf.frame_index, max_label, options.segmentation, classes.size());
    const double ms = sw.ElapsedMs();
    summary.ms_segmentation += ms;
    timing_rows.push_back(fmt::format("{},{},segmentation,{:.4f}\n", kf.frame_index, kf.t_ns, ms));
    return labels_by_frame.emplace(kf.frame_index, std::move(labels)).first->second;
  };

  // The live view: the keyframes' depth grids with their current poses, once a second.
  std::unique_ptr<LiveViewServer> live;
  mapping::MapViewerOptions live_viewer = options.viewer;
  live_viewer.unit = depth ? "mm" : "SLAM units";  // a depth prior makes SLAM metric
  if (live_viewer.max_points == 0) live_viewer.max_points = mapping::MapViewerOptions().max_points;
  if (options.live_view_port >= 0) {
    live = std::make_unique<LiveViewServer>(
        options.live_view_port, fmt::format("{}: live", InputName(options.input)), live_viewer);
    summary.live_view_url = live->url();
    PERSEUS_LOG_INFO("live view: {} (open it in a browser)", live->url());
  }
  // Once a second, or less often when an update costs more than 5% of that time (a long run's
  // update takes 10-90 ms: 20 to 190 keyframes, `perseus_benchmarks --benchmark_filter=LiveView`).
  Stopwatch since_live;
  double live_interval_s = 1.0;
  auto publish_live = [&](bool now) {
    if (!live || (!now && since_live.ElapsedSeconds() < live_interval_s)) return;
    since_live.Restart();
    Stopwatch cost;
    const std::vector<slam::KeyframeResult> kfs = slam.keyframes();
    const std::string status =
        total > 0 ? fmt::format("frame {} of {}, {} keyframes", summary.frames, total, kfs.size())
                  : fmt::format("frame {}, {} keyframes", summary.frames, kfs.size());
    if (kfs.empty()) {
      live->SetStatus(status);
      return;
    }
    if (segmenter) {
      for (const auto& kf : kfs) labels_of(kf);
    }
    mapping::ViewerPath path{"camera path (keyframes)", {}};
    for (const auto& kf : kfs) path.points.push_back(kf.world_from_cam.translation());
    live->Publish(mapping::MapViewerData(LiveMapLayers(kfs, slam.grid(), labels_by_frame, classes,
                                                       options.map.min_inverse_depth,
                                                       options.map.max_depth_over_median),
                                         {path}, live_viewer),
                  status);
    live_interval_s = std::max(1.0, 20 * cost.ElapsedSeconds());
  };

  Pacer pacer(options.realtime);
  summary.realtime = options.realtime;
  auto consume = [&](PreparedFrame p) {
    frame_t_ns[p.index] = p.t_ns;
    if (options.realtime) {
      summary.realtime_lag_ms = pacer.LagMs(p.t_ns);
      summary.max_realtime_lag_ms = std::max(summary.max_realtime_lag_ms, summary.realtime_lag_ms);
    }
    slam::SlamFrame sf;
    sf.image = p.image;
    sf.valid = pre.valid_mask();
    sf.t_ns = p.t_ns;
    timing_rows.push_back(
        fmt::format("{},{},preprocess,{:.4f}\n", p.index, p.t_ns, p.ms_preprocess));
    if (depth) {
      // The depth model runs only on the frames SLAM makes keyframes (the SLAM is not threaded
      // here, so this runs inside Track() below, while `p` is alive).
      sf.depth_source = [&] {
        Stopwatch sw;
        bool dropped = false;
        cv::Mat d = stages.DepthPrior(p, &dropped);
        const double ms = sw.ElapsedMs();
        summary.ms_depth += ms;
        depth_ms[p.index] = ms;
        ++summary.depth_frames;
        if (dropped) summary.depth_invalid_frames.push_back(p.index);
        timing_rows.push_back(fmt::format("{},{},depth,{:.4f}\n", p.index, p.t_ns, ms));
        return d;
      };
    }
    slam.Track(std::move(sf));
    summary.ms_preprocess += p.ms_preprocess;
    ++summary.frames;
    progress.Increment();
    publish_live(false);
  };

  // The streaming phase: every frame read, preprocessed, given its depth prior and tracked
  // (with --threaded the first three overlap the tracking). Its rate is the live frame rate.
  Stopwatch streaming;
  if (!options.threaded) {
    pacer.Wait(first.t_ns);
    consume(stages.Prepare(first));
    Frame f;
    while (source->Next(&f)) {
      pacer.Wait(f.t_ns);
      consume(stages.Prepare(f));
    }
  } else {
    BoundedQueue<PreparedFrame> queue(options.queue_capacity);
    std::exception_ptr producer_error;
    std::thread producer([&] {
      try {
        pacer.Wait(first.t_ns);
        queue.Push(stages.Prepare(first));
        Frame f;
        while (source->Next(&f)) {
          pacer.Wait(f.t_ns);
          if (!queue.Push(stages.Prepare(f))) break;
        }
      } catch (...) {
        producer_error = std::current_exception();
      }
      queue.Shutdown();
    });
    try {
      while (auto p = queue.Pop()) consume(std::move(*p));
    } catch (...) {
      queue.Shutdown();
      producer.join();
      throw;
    }
    producer.join();
    if (producer_error) std::rethrow_exception(producer_error);
  }
  summary.live_fps = summary.frames / std::max(1e-9, streaming.ElapsedSeconds());
  progress.Finish();
  // The work after the stream, step by step (each round's correspondences and BA).
  std::optional<ProgressReporter> backend;
  auto backend_progress = [&](const std::string& label) {
    return [&, label](int done, int total) {
      if (!backend) backend.emplace(label, total, options.progress);
      backend->Update(done);
      if (done == total) {
        backend->Finish();
        backend.reset();
      }
    };
  };
  publish_live(true);  // the last keyframes of the stream
  if (live) live->SetStatus("the stream has ended: global BA");
  slam.Finish(backend_progress("global BA"));
  if (!options.robot_log.empty() && options.robot_refinement.enabled &&
      (slam.metric() || options.robot_refinement.in_rgb_mode)) {
    // The robot's camera positions at the keyframes, into the SLAM frame through a first
    // similarity (and its clock offset), as position priors of one more global BA.
    if (live) live->SetStatus("the stream has ended: BA with the robot");
    const registration::TrajectoryAlignment first = registration::AlignTrajectoryToRobot(
        slam.trajectory(), robot, ee_from_cam, options.registration);
    const Sim3 slam_from_base = first.base_from_slam.Inverse();
    const auto& rr = options.robot_refinement;
    const int64_t half_window =
        static_cast<int64_t>(std::llround(rr.smoothing_half_window_s * 1e9));
    std::vector<slam::KnownPosition> positions;
    for (const slam::KeyframeResult& kf : slam.keyframes()) {
      int samples = 0;
      std::optional<Vec3> q = registration::SmoothedRobotCameraPosition(
          robot, ee_from_cam, kf.t_ns, first.time_offset_ns, half_window, &samples);
      if (!q) {
        const auto base_from_ee = robot.At(kf.t_ns + first.time_offset_ns);
        if (!base_from_ee) continue;
        q = (*base_from_ee * ee_from_cam).translation();
        samples = 1;
      }
      const double sigma_mm = rr.robot_noise_mm / std::sqrt(static_cast<double>(samples));
      positions.push_back({kf.t_ns, slam_from_base * *q, sigma_mm / first.base_from_slam.scale()});
    }
    slam.RefineWithPositions(
        positions, rr.slam,
        backend_progress(fmt::format("BA with the robot ({} keyframes)", positions.size())));
  }

  // Per-frame tracking time and status.
  const auto& results = slam.frame_results();
  std::string frames_csv = "frame,t_ns,status,keyframe,flow_px,confident_fraction,ms,reason\n";
  {
    int k = 0;
    for (const auto& [index, t_ns] : frame_t_ns) {
      if (k >= static_cast<int>(results.size())) break;
      const slam::FrameResult& r = results[k++];
      const auto d = depth_ms.find(index);
      const double track_ms = r.time_ms - (d == depth_ms.end() ? 0.0 : d->second);
      summary.ms_track += track_ms;
      const bool lost = r.status == slam::TrackingStatus::kLost;
      summary.frames_lost += lost;
      timing_rows.push_back(fmt::format("{},{},track,{:.4f}\n", index, t_ns, track_ms));
      frames_csv +=
          fmt::format("{},{},{},{},{:.3f},{:.3f},{:.3f},{}\n", index, t_ns, lost ? "lost" : "ok",
                      r.keyframe ? 1 : 0, r.flow_px, r.confident_fraction, track_ms, r.reason);
    }
  }
  const slam::SlamTiming& st = slam.timing();
  summary.global_ba_s = st.global_ba_s;
  summary.robot_refinement_s = st.refine_s;
  timing_rows.push_back(fmt::format("-1,0,global_ba,{:.4f}\n", st.global_ba_s * 1e3));
  if (st.refine_s > 0)
    timing_rows.push_back(fmt::format("-1,0,robot_refinement,{:.4f}\n", st.refine_s * 1e3));
  timing_rows.push_back(fmt::format("-1,0,trajectory_filler,{:.4f}\n", st.filler_s * 1e3));
  summary.restarts = slam.num_restarts();
  if (summary.frames_lost > 0) {
    summary.warnings.push_back(fmt::format(
        "{} of {} frames were lost (frames.csv says which and why); "
        "tracking {} {} time(s)",
        summary.frames_lost, summary.frames, summary.restarts > 0 ? "restarted" : "recovered",
        std::max(1, summary.restarts)));
  }
  if (!summary.depth_invalid_frames.empty()) {
    summary.warnings.push_back(fmt::format(
        "the depth prior was mostly invalid in {} of {} keyframe(s) (frame {}) and was skipped "
        "there",
        summary.depth_invalid_frames.size(), summary.depth_frames,
        fmt::join(summary.depth_invalid_frames, ", ")));
  }

  // --- Keyframes: segmentation and the map. What runs now shows on one bar (and on the live
  // page), a step a stage.
  ProgressReporter outputs("map and outputs", 6, options.progress);
  auto stage = [&](int done, const std::string& what) {
    outputs.Update(done, what);
    if (live) live->SetStatus("the stream has ended: " + what);
  };
  stage(0, "keyframe segmentation");
  const std::vector<slam::KeyframeResult> kfs = slam.keyframes();
  summary.keyframes = static_cast<int>(kfs.size());
  PERSEUS_CHECK(!kfs.empty(), "run: SLAM produced no keyframes from {} frames ({} lost)",
                summary.frames, summary.frames_lost);
  if (!options.gt_depth.empty()) {
    const DepthError e = KeyframeDepthError(kfs, options.gt_depth, pre, options.slam.stride);
    summary.keyframe_depth_error = slam.metric() ? e.as_is : e.after_scale;
    summary.keyframe_depth_error_after_scale = e.after_scale;
    summary.depth_error_scale = e.scale;
  }
  std::vector<mapping::MapKeyframe> map_kfs(kfs.size());
  for (size_t k = 0; k < kfs.size(); ++k) {
    const slam::KeyframeResult& kf = kfs[k];
    mapping::MapKeyframe& m = map_kfs[k];
    m.id = static_cast<uint32_t>(kf.frame_index);
    m.t_ns = kf.t_ns;
    m.world_from_cam = kf.world_from_cam;
    m.camera = pre.output_camera();
    m.image = kf.image;
    m.inv_depth = kf.inv_depth;
    m.valid_mask = kf.valid.empty() ? pre.valid_mask() : kf.valid;
    m.prior_support = kf.prior_support;
    if (segmenter) m.labels = labels_of(kf);
  }
  stage(1, "the segmented map");
  Stopwatch map_watch;
  mapping::SegmentedMap map =
      mapping::BuildSegmentedMap(map_kfs, classes, options.MapOptionsFor(options.mode));
  summary.ms_mapping = map_watch.ElapsedMs();
  timing_rows.push_back(fmt::format("-1,0,mapping,{:.4f}\n", summary.ms_mapping));

  // --- Registration to the robot: the map and trajectory into the base frame, in mm.
  stage(2, "registration to the robot");
  Trajectory trajectory = slam.trajectory();
  Sim3 out_from_slam;                           // identity unless registered
  std::map<uint32_t, Sim3> keyframe_from_slam;  // per keyframe id, with the scale drift
  summary.metric = slam.metric();
  summary.frame = slam.metric() ? "SLAM (mm, from the depth prior)" : "SLAM (arbitrary units)";
  if (!options.robot_log.empty()) {
    // Every frame's pose after global BA (keyframes and the refined poses between them): a
    // short sequence has few keyframes, and the scale and clock offset need many pairs.
    summary.registration =
        registration::AlignTrajectoryToRobot(trajectory, robot, ee_from_cam, options.registration);
    out_from_slam = summary.registration.base_from_slam;
    summary.registered = true;
    summary.metric = true;
    summary.frame = "robot base (mm)";
    std::vector<StampedPose> poses = trajectory.poses();
    if (options.scale_drift.enabled) {
      try {
        summary.scale_drift = registration::FitScaleDrift(
            trajectory, robot, ee_from_cam, summary.registration, options.scale_drift);
        summary.scale_drift_corrected = true;
      } catch (const InputError& e) {
        summary.warnings.push_back(fmt::format(
            "{}; the map is placed with the one similarity, its scale drift not corrected",
            e.what()));
      }
    }
    // registration.png: the paths, each pose's distance to the robot's camera, the scale drift.
    PERSEUS_CHECK(
        cv::imwrite(
            staging + "/registration.png",
            registration::RenderRegistrationPicture(
                registration::MakeRegistrationTrack(
                    trajectory, robot, ee_from_cam, summary.registration,
                    summary.scale_drift_corrected ? &summary.scale_drift : nullptr,
                    static_cast<int64_t>(options.robot_refinement.smoothing_half_window_s * 1e9)),
                fmt::format("registration to the robot: scale {:.4f} mm per SLAM unit, "
                            "clock offset {:+.0f} ms",
                            summary.registration.base_from_slam.scale(),
                            1e-6 * summary.registration.time_offset_ns))),
        "run: cannot write {}/registration.png", options.out_dir);
    if (summary.scale_drift_corrected) {
      for (const auto& kf : kfs) {
        keyframe_from_slam[static_cast<uint32_t>(kf.frame_index)] = summary.scale_drift.At(kf.t_ns);
      }
      mapping::TransformMapPerKeyframe(keyframe_from_slam, &map);
      std::vector<StampedPose> corrected = poses;
      for (size_t i = 0; i < corrected.size(); ++i) {
        corrected[i].pose = summary.scale_drift.base_from_slam[i].TransformPose(corrected[i].pose);
      }
      WriteTum(staging + "/trajectory_corrected.tum", Trajectory(std::move(corrected)));
      registration::WriteScaleDriftCsv(staging + "/scale_drift.csv", summary.scale_drift,
                                       summary.registration);
    } else {
      mapping::TransformMap(out_from_slam, &map);
    }
    for (auto& p : poses) p.pose = out_from_slam.TransformPose(p.pose);
    trajectory = Trajectory(std::move(poses));
    registration::WriteRegistrationYaml(staging + "/registration.yaml", summary.registration);
  }
  // Where each keyframe goes: its own similarity with the scale drift, else the one.
  auto keyframe_out_from_slam = [&](const slam::KeyframeResult& kf) -> const Sim3& {
    if (keyframe_from_slam.empty()) return out_from_slam;
    return keyframe_from_slam.at(static_cast<uint32_t>(kf.frame_index));
  };
  summary.points = map.all.size();
  summary.target_points = map.target.size();

  // --- Outputs (all into the staging folder, then renamed into place).
  stage(3, "map.ply, map.png, map.html");
  mapping::WriteSegmentedMap(staging, map, classes);
  WriteTum(staging + "/trajectory.tum", trajectory);
  {
    // map.png: the map opened along the lumen, with the keyframes' camera path.
    std::vector<Eigen::Vector3d> path;
    for (const auto& kf : kfs) {
      path.push_back(keyframe_out_from_slam(kf).TransformPose(kf.world_from_cam).translation());
    }
    mapping::MapPictureOptions picture;
    picture.unit = summary.metric ? "mm" : "SLAM units";
    const std::string title =
        fmt::format("{}: {} keyframes, {} points; {}", InputName(options.input), kfs.size(),
                    map.all.size(), summary.frame);
    PERSEUS_CHECK(cv::imwrite(staging + "/map.png",
                              mapping::RenderMapPicture(map, path, classes, picture, title)),
                  "run: cannot write {}/map.png", options.out_dir);
    // map.html: the same map in 3D. Without three.js the run goes on and says so.
    if (options.viewer.max_points > 0) {
      mapping::MapViewerOptions viewer = options.viewer;
      viewer.unit = picture.unit;
      std::vector<mapping::ViewerPath> paths = {{"camera path (keyframes)", path}};
      if (summary.registered) {  // where the robot held the camera at the same instants
        mapping::ViewerPath held{"robot-held camera", {}, Color8(0, 200, 255)};
        for (const auto& kf : kfs) {
          const auto base_from_ee = robot.At(kf.t_ns + summary.registration.time_offset_ns);
          if (base_from_ee) held.points.push_back((*base_from_ee * ee_from_cam).translation());
        }
        paths.push_back(std::move(held));
      }
      try {
        std::string data =
            mapping::MapViewerData(mapping::SegmentedMapLayers(map, classes), paths, viewer);
        WriteTextFileAtomically(staging + "/map.html", mapping::MapViewerPage(data, title, viewer));
        summary.viewer_written = true;
        if (live) {  // the final map, filtered and registered
          live->Publish(std::move(data),
                        fmt::format("the final map: {} points, {}", map.all.size(), summary.frame));
        }
      } catch (const InputError& e) {
        summary.warnings.push_back(fmt::format("map.html not written: {}", e.what()));
      }
    }
  }
  stage(4, "keyframes/, keyframes.png");
  {
    std::vector<eval::KeyframeView> views;
    std::vector<int> indices;
    // keyframes.png: six keyframes spread over the run (the first and the last among them).
    std::vector<mapping::KeyframeTile> tiles;
    std::vector<bool> on_sheet(kfs.size(), false);
    const size_t sheet_rows = std::min<size_t>(6, kfs.size());
    for (size_t i = 0; i < sheet_rows; ++i) {
      on_sheet[sheet_rows == 1 ? 0
                               : (i * (kfs.size() - 1) + (sheet_rows - 1) / 2) / (sheet_rows - 1)] =
          true;
    }
    for (size_t k = 0; k < kfs.size(); ++k) {
      const Sim3& to_out = keyframe_out_from_slam(kfs[k]);
      const double s = to_out.scale();
      eval::KeyframeView v{kfs[k].t_ns, to_out.TransformPose(kfs[k].world_from_cam),
                           pre.output_camera(), cv::Mat(), cv::Mat()};
      v.mask = map_kfs[k].labels.empty()
                   ? cv::Mat(v.camera.height(), v.camera.width(), CV_8U, cv::Scalar(0))
                   : map_kfs[k].labels;
      cv::Mat inv = mapping::UpsampleInverseDepth(map_kfs[k], options.map);
      cv::Mat d(inv.size(), CV_32F, cv::Scalar(0));
      for (int r = 0; r < inv.rows; ++r) {
        for (int c = 0; c < inv.cols; ++c) {
          const float x = inv.at<float>(r, c);
          if (x > options.map.min_inverse_depth) d.at<float>(r, c) = static_cast<float>(s / x);
        }
      }
      v.depth = d;
      if (on_sheet[k]) {
        tiles.push_back({kfs[k].frame_index, map_kfs[k].image, map_kfs[k].labels, d});
      }
      views.push_back(std::move(v));
      indices.push_back(kfs[k].frame_index);
    }
    eval::WriteKeyframeViews(staging + "/keyframes", staging + "/masks", views, indices);
    const std::string sheet_title =
        fmt::format("{} of {} keyframes: the frame, its segmentation, its depth after BA",
                    tiles.size(), kfs.size());
    PERSEUS_CHECK(
        cv::imwrite(staging + "/keyframes.png",
                    mapping::RenderKeyframeSheet(
                        tiles, classes, summary.metric ? "mm" : "SLAM units", sheet_title)),
        "run: cannot write {}/keyframes.png", options.out_dir);
  }
  if (!options.gt_masks.empty()) {
    const std::string dir = staging + "/gt_masks";
    EnsureWritableDirectory(dir);
    const std::vector<std::string> files = ListImages(options.gt_masks);
    for (const auto& kf : kfs) {
      PERSEUS_CHECK(kf.frame_index < static_cast<int>(files.size()),
                    "run: {} has no ground-truth mask for frame {}", options.gt_masks,
                    kf.frame_index);
      const cv::Mat raw = cv::imread(files[kf.frame_index], cv::IMREAD_UNCHANGED);
      PERSEUS_CHECK(!raw.empty() && raw.type() == CV_8U, "run: {} is not an 8-bit label map",
                    files[kf.frame_index]);
      const std::string path = fmt::format("{}/{:06d}.png", dir, kf.frame_index);
      WriteFileAtomically(path, [&](const std::string& tmp) {
        PERSEUS_CHECK(cv::imwrite(tmp, pre.ProcessLabels(raw)), "run: cannot write {}", path);
      });
    }
  }
  stage(5, "timing, summary, report");
  WriteTimingCsv(staging + "/timing.csv", timing_rows);
  WriteTextFileAtomically(staging + "/frames.csv", frames_csv);

  summary.wall_s = wall.ElapsedSeconds();
  summary.fps = summary.frames / std::max(1e-9, summary.wall_s);
  double online_ms = summary.ms_preprocess + summary.ms_depth + summary.ms_track +
                     summary.ms_segmentation + summary.ms_mapping + st.filler_s * 1e3;
  summary.ms_per_frame_before_global_ba = online_ms / std::max(1, summary.frames);
  summary.ms_per_frame_after_global_ba =
      (online_ms + (st.global_ba_s + st.refine_s) * 1e3) / std::max(1, summary.frames);
  summary.out_dir = output.target();

  nlohmann::json j;
  j["frames"] = summary.frames;
  j["frames_lost"] = summary.frames_lost;
  j["keyframes"] = summary.keyframes;
  j["restarts"] = summary.restarts;
  j["points"] = summary.points;
  j["target_points"] = summary.target_points;
  j["wall_s"] = summary.wall_s;
  j["fps"] = summary.fps;
  j["live_fps"] = summary.live_fps;
  if (summary.realtime) {
    j["realtime_lag_ms"] = {{"last", summary.realtime_lag_ms},
                            {"max", summary.max_realtime_lag_ms}};
  }
  j["ms_per_frame_before_global_ba"] = summary.ms_per_frame_before_global_ba;
  j["ms_per_frame_after_global_ba"] = summary.ms_per_frame_after_global_ba;
  if (std::isfinite(summary.keyframe_depth_error)) {
    j["keyframe_depth_median_relative_error"] = summary.keyframe_depth_error;
    j["keyframe_depth_median_relative_error_after_scale"] =
        summary.keyframe_depth_error_after_scale;
    j["keyframe_depth_error_scale"] = summary.depth_error_scale;
  }
  j["global_ba_s"] = summary.global_ba_s;
  if (summary.robot_refinement_s > 0) j["robot_refinement_s"] = summary.robot_refinement_s;
  if (depth) {
    j["depth_model_frames"] = summary.depth_frames;  // the keyframes (and rejected candidates)
    j["depth_prior_dropped_frames"] = summary.depth_invalid_frames;
  }
  j["ms"] = {{"preprocess", summary.ms_preprocess},
             {"depth", summary.ms_depth},
             {"track", summary.ms_track},
             {"segmentation", summary.ms_segmentation},
             {"mapping", summary.ms_mapping}};
  j["mode"] = FrameDescription(options);
  if (!summary.depth_kind.empty()) j["depth_kind"] = summary.depth_kind;
  if (!summary.depth_source.empty()) j["depth_source"] = summary.depth_source;
  j["frame"] = summary.frame;
  j["metric"] = summary.metric;
  j["classes"] = summary.class_names;
  if (summary.registered) {
    const auto& reg = summary.registration;
    j["registration"] = {{"scale", reg.base_from_slam.scale()},
                         {"position_rmse_mm", reg.position_rmse_mm},
                         {"rotation_rmse_deg", reg.rotation_rmse_deg},
                         {"inliers", reg.num_inliers},
                         {"pairs", reg.num_pairs},
                         {"time_offset_s", reg.time_offset_ns * 1e-9}};
    if (summary.scale_drift_corrected) {
      const auto& d = summary.scale_drift;
      j["registration"]["scale_drift"] = {{"min", d.min_scale},
                                          {"max", d.max_scale},
                                          {"knot_spacing_s", options.scale_drift.knot_spacing_s},
                                          {"rmse_before_mm", d.rmse_before_mm},
                                          {"rmse_after_mm", d.rmse_after_mm},
                                          {"inliers", d.num_inliers},
                                          {"pairs", d.num_pairs}};
    }
  }
  j["warnings"] = summary.warnings;
  WriteTextFileAtomically(staging + "/summary.json", j.dump(2) + "\n");
  WriteRunReport(staging, summary);
  outputs.Update(6);
  outputs.Finish();

  output.Commit();
  for (const auto& w : summary.warnings) PERSEUS_LOG_WARN("{}", w);
  if (live) {
    live->SetStatus(fmt::format("done: {} points, {}; the same map is in {}/map.html",
                                summary.points, summary.frame, summary.out_dir));
    summary.live_view_maps = live->version();
    live->Linger(3.0);  // an open page fetches the final map before the server goes
  }
  return summary;
}

slam::DepthPriorKind ParseDepthKind(const std::string& text, const std::string& what) {
  if (text == "model") return slam::DepthPriorKind::kModel;
  PERSEUS_CHECK(text == "measured", "{}: expected model or measured, found '{}'", what, text);
  return slam::DepthPriorKind::kMeasured;
}

std::string FormatRunSummaryTable(const RunSummary& s) {
  std::string t;
  auto row = [&](const std::string& k, const std::string& v) {
    t += fmt::format("| {:<36} | {:>22} |\n", k, v);
  };
  t += fmt::format("| {:<36} | {:>22} |\n|{:-<38}|{:->24}|\n", "run summary", "", "", "");
  row("frames (lost)", fmt::format("{} ({})", s.frames, s.frames_lost));
  if (!s.depth_kind.empty()) {
    row("depth prior", s.depth_kind + (s.depth_kind == "model" && !s.depth_source.empty()
                                           ? " (" + s.depth_source + ")"
                                           : ""));
  }
  row("keyframes", fmt::format("{}", s.keyframes));
  row("points / target points", fmt::format("{} / {}", s.points, s.target_points));
  row("map frame", s.frame);
  row("frames per second (live, streaming)", fmt::format("{:.1f}", s.live_fps));
  if (s.realtime) {
    row("  behind the camera, last / worst",
        fmt::format("{:.0f} / {:.0f} ms", s.realtime_lag_ms, s.max_realtime_lag_ms));
  }
  row("frames per second (whole run)", fmt::format("{:.1f}", s.fps));
  row("time per frame before global BA", fmt::format("{:.1f} ms", s.ms_per_frame_before_global_ba));
  row("time per frame after global BA", fmt::format("{:.1f} ms", s.ms_per_frame_after_global_ba));
  row("global BA", fmt::format("{:.2f} s", s.global_ba_s));
  if (s.robot_refinement_s > 0)
    row("  again with the robot's positions", fmt::format("{:.2f} s", s.robot_refinement_s));
  if (std::isfinite(s.keyframe_depth_error)) {
    row("keyframe depth error (median rel.)",
        fmt::format("{:.2f} %", 100 * s.keyframe_depth_error));
    if (s.metric) {
      row("  after one global scale (gt / map)",
          fmt::format("{:.2f} % (x{:.4f})", 100 * s.keyframe_depth_error_after_scale,
                      s.depth_error_scale));
    }
  }
  if (s.frames > 0) {
    row("  preprocess / depth / track (per frame)",
        fmt::format("{:.1f} / {:.1f} / {:.1f} ms", s.ms_preprocess / s.frames,
                    s.ms_depth / s.frames, s.ms_track / s.frames));
  }
  if (s.depth_frames > 0) {
    row("  depth model (keyframes only)",
        fmt::format("{} frames, {:.1f} ms each", s.depth_frames, s.ms_depth / s.depth_frames));
  }
  if (s.registered) {
    row("registration RMSE", fmt::format("{:.3f} mm, {:.2f}°", s.registration.position_rmse_mm,
                                         s.registration.rotation_rmse_deg));
    row("registration scale", fmt::format("{:.4f} mm/unit", s.registration.base_from_slam.scale()));
    row("registration inliers",
        fmt::format("{} / {}", s.registration.num_inliers, s.registration.num_pairs));
    row("clock offset (robot − video)",
        fmt::format("{:.1f} ms", s.registration.time_offset_ns * 1e-6));
    if (s.scale_drift_corrected) {
      row("scale drift against the robot",
          fmt::format("{:.1f} to {:+.1f}%", 100 * (s.scale_drift.min_scale - 1),
                      100 * (s.scale_drift.max_scale - 1)));
      row("  RMSE after its correction", fmt::format("{:.3f} mm", s.scale_drift.rmse_after_mm));
    }
  }
  return t;
}

std::string FormatRunSummary(const RunSummary& s) {
  return FormatRunSummaryTable(s) +
         fmt::format("outputs in {} (open report.html: the map, six keyframes, these figures{})\n",
                     s.out_dir, s.viewer_written ? "; map.html: the map in 3D" : "");
}

}  // namespace perseus::pipeline

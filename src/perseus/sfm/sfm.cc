#include "perseus/sfm/sfm.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "perseus/camera/calibration_io.h"
#include "perseus/eval/keyframe_views_io.h"
#include "perseus/io/dataset.h"
#include "perseus/io/robot_log_io.h"
#include "perseus/io/trajectory_io.h"
#include "perseus/io/transform_io.h"
#include "perseus/mapping/segmented_map.h"
#include "perseus/models/model_card.h"
#include "perseus/models/precomputed.h"
#include "perseus/models/segmenter.h"
#include "perseus/sfm/colmap_model.h"
#include "perseus/sfm/subprocess.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/logging.h"
#include "perseus/util/timer.h"

namespace perseus::sfm {

namespace fs = std::filesystem;

Matcher ParseMatcher(const std::string& text) {
  if (text == "sequential") return Matcher::kSequential;
  if (text == "exhaustive") return Matcher::kExhaustive;
  PERSEUS_THROW_INPUT("--matcher: expected sequential or exhaustive, found '{}'", text);
}

const char* MatcherName(Matcher m) {
  return m == Matcher::kSequential ? "sequential" : "exhaustive";
}

void SfmOptions::Validate() const {
  PERSEUS_CHECK(!input.empty(), "sfm: --input is required");
  PERSEUS_CHECK(!camera_path.empty(), "sfm: --camera is required");
  PERSEUS_CHECK(!out_dir.empty(), "sfm: --out is required");
  PERSEUS_CHECK(robot_log.empty() == handeye.empty(),
                "sfm: --robot and --handeye go together (the robot log needs the hand-eye "
                "calibration ee_from_cam to know where the camera is)");
  PERSEUS_CHECK(source.Check(), "sfm: invalid frame source options");
  PERSEUS_CHECK(preprocess.Check(), "sfm: invalid preprocessing options");
  PERSEUS_CHECK(registration.Check(), "sfm: invalid registration options");
  PERSEUS_CHECK(overlap >= 1, "sfm: --overlap must be at least 1, found {}", overlap);
  PERSEUS_CHECK(num_threads >= 0, "sfm: the number of threads must be >= 0, found {}", num_threads);
  PERSEUS_CHECK(sift_peak_threshold > 0 && sift_max_features > 0, "sfm: invalid SIFT options");
  PERSEUS_CHECK(min_registered_fraction >= 0 && min_registered_fraction <= 1,
                "sfm: min_registered_fraction must be in [0, 1], found {}",
                min_registered_fraction);
  PERSEUS_CHECK(depth_splat_radius >= 0, "sfm: depth_splat_radius must be >= 0");
  PERSEUS_CHECK(model_threads >= 1, "sfm: model_threads must be >= 1");
}

std::string FindColmap(const std::string& colmap_option) {
  std::string spec = colmap_option;
  std::string where = "--colmap";
  if (spec.empty()) {
    const char* env = std::getenv("PERSEUS_COLMAP");
    if (env != nullptr && env[0] != '\0') {
      spec = env;
      where = "PERSEUS_COLMAP";
    }
  }
  if (spec.empty()) {
    const std::string found = FindExecutable("colmap");
    PERSEUS_CHECK(!found.empty(),
                  "sfm: COLMAP is not installed (no `colmap` on PATH): install the `colmap` "
                  "package (Debian/Ubuntu: apt-get install colmap) or set PERSEUS_COLMAP to the "
                  "binary");
    return found;
  }
  const std::string found = FindExecutable(spec);
  PERSEUS_CHECK(!found.empty(),
                "sfm: COLMAP not found: {} = '{}' is not an executable file or a program on PATH "
                "(install the `colmap` package: apt-get install colmap)",
                where, spec);
  return found;
}

namespace {

bool IsModelCard(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  return ext == ".yaml" || ext == ".yml";
}

// Progress from COLMAP's output lines: "Processed file [i/N]" (features), "Matching image [i/N]"
// (sequential), "Matching block [i/M, j/M]" (exhaustive), "Registering image #id (n)" (mapper).
void ParseProgress(const std::string& line, ProgressReporter* progress) {
  int a = 0, b = 0, c = 0, d = 0;
  if (std::sscanf(line.c_str(), "Processed file [%d/%d]", &a, &b) == 2 ||
      std::sscanf(line.c_str(), "Matching image [%d/%d]", &a, &b) == 2) {
    progress->Update(a);
  } else if (std::sscanf(line.c_str(), "Matching block [%d/%d, %d/%d]", &a, &b, &c, &d) == 4) {
    progress->Update(static_cast<int64_t>(a - 1) * d + c);
  } else if (std::sscanf(line.c_str(), "Registering image #%d (%d)", &a, &b) == 2) {
    progress->Update(b, fmt::format("image #{}", a));
  }
}

// One registered frame after conversion.
struct RegisteredFrame {
  int64_t image_id = 0;
  size_t frame = 0;  // position in the list of frames given to COLMAP
  SE3 world_from_cam;
};

}  // namespace

SfmSummary RunSfm(const SfmOptions& options) {
  options.Validate();
  Stopwatch wall;
  SfmSummary summary;
  summary.colmap = FindColmap(options.colmap);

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
  std::unique_ptr<models::Segmenter> segmenter;
  bool seg_precomputed = false;
  if (!options.segmentation.empty()) {
    if (IsModelCard(options.segmentation)) {
      segmenter =
          models::LoadSegmenter(options.segmentation, models::ModelOptions{options.model_threads});
      seg_precomputed = segmenter->card().runtime == models::Runtime::kPrecomputed;
    } else {
      segmenter = models::CreatePrecomputedSegmenter(models::PrecomputedFolderCard(
          options.segmentation, models::Task::kSegmentation, "sfm: --seg"));
      seg_precomputed = true;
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
  std::vector<std::string> gt_mask_files;
  if (!options.gt_masks.empty()) gt_mask_files = ListImages(options.gt_masks);

  // Staging folder beside the output; COLMAP's workspace inside it.
  StagedFolder output(options.out_dir, "sfm");
  const std::string& staging = output.path();
  const std::string work = staging + "/colmap";
  const std::string image_dir = work + "/images";
  const std::string mask_dir = work + "/masks";
  EnsureWritableDirectory(image_dir);
  const std::string log_path = staging + "/colmap.log";
  const std::string failed_log = output.target() + ".colmap.log";
  std::error_code ec;
  fs::remove(failed_log, ec);

  // --- Preprocessing: exactly as `perseus run` (circle from the first frame unless given).
  Frame first;
  PERSEUS_CHECK(source->Next(&first), "sfm: {} has no frames", options.input);
  PreprocessorOptions pre_options = options.preprocess;
  if (!pre_options.circle.valid() && options.detect_circle) {
    pre_options.circle = DetectEndoscopeCircle(first.image);
  }
  const Preprocessor pre(*calib.camera, pre_options);
  const PinholeCamera& cam = pre.output_camera();
  const bool all_valid =
      static_cast<size_t>(cv::countNonZero(pre.valid_mask())) == pre.valid_mask().total();
  if (!all_valid) EnsureWritableDirectory(mask_dir);

  struct InputFrame {
    int64_t index = 0;
    int64_t t_ns = 0;
    std::string name;  // image name given to COLMAP
    cv::Mat labels;    // rectified label map (empty without segmentation)
  };
  std::vector<InputFrame> frames;
  std::map<std::string, size_t> frame_by_name;
  std::vector<std::string> timing_rows;
  {
    int64_t total = source->num_frames();
    if (total > 0 && options.source.every > 1)
      total = (total + options.source.every - 1) / options.source.every;
    if (options.source.max_frames > 0 && total > 0)
      total = std::min(total, options.source.max_frames);
    ProgressReporter progress("sfm preprocess", total, options.progress);
    Frame f = first;
    bool have = true;
    while (have) {
      InputFrame in;
      in.index = f.index;
      in.t_ns = f.t_ns;
      in.name = fmt::format("{:06d}.png", f.index);
      Stopwatch sw;
      const cv::Mat image = pre.Process(f.image).image;
      const std::string path = image_dir + "/" + in.name;
      PERSEUS_CHECK(cv::imwrite(path, image), "sfm: cannot write {}", path);
      if (!all_valid) {
        // COLMAP's masks: <image name>.png, zero where no feature may be detected.
        const std::string mpath = mask_dir + "/" + in.name + ".png";
        PERSEUS_CHECK(cv::imwrite(mpath, pre.valid_mask()), "sfm: cannot write {}", mpath);
      }
      const double ms_pre = sw.ElapsedMs();
      summary.s_preprocess += ms_pre * 1e-3;
      timing_rows.push_back(fmt::format("{},{},preprocess,{:.4f}\n", f.index, f.t_ns, ms_pre));
      if (segmenter) {
        sw.Restart();
        const models::FrameRef ref{f.index, f.t_ns};
        if (seg_precomputed) {
          const cv::Mat raw_sized(f.image.size(), CV_8UC3, cv::Scalar::all(0));
          in.labels = pre.ProcessLabels(segmenter->Segment(raw_sized, ref).labels);
        } else {
          in.labels = segmenter->Segment(image, ref).labels;
        }
        double max_label = 0;
        cv::minMaxLoc(in.labels, nullptr, &max_label);
        PERSEUS_CHECK(max_label < static_cast<double>(classes.size()),
                      "sfm: the segmentation of frame {} has label {}, but {} names only {} "
                      "classes",
                      f.index, max_label, options.segmentation, classes.size());
        const double ms = sw.ElapsedMs();
        summary.s_segmentation += ms * 1e-3;
        timing_rows.push_back(fmt::format("{},{},segmentation,{:.4f}\n", f.index, f.t_ns, ms));
      }
      frame_by_name[in.name] = frames.size();
      frames.push_back(std::move(in));
      progress.Increment();
      have = source->Next(&f);
    }
  }
  summary.frames = static_cast<int>(frames.size());
  PERSEUS_CHECK(summary.frames >= 2, "sfm: {} has {} frame(s); structure from motion needs several",
                options.input, summary.frames);

  // --- COLMAP, one step after the other. A failure keeps the log beside the output folder.
  const int threads = options.num_threads > 0
                          ? options.num_threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const std::string nt = std::to_string(threads);
  const std::string db = work + "/database.db";
  auto fail = [&](const std::string& message) {
    fs::copy_file(log_path, failed_log, fs::copy_options::overwrite_existing, ec);
    throw Error(fmt::format("{}; COLMAP's output is in {}", message, failed_log));
  };
  auto run = [&](const std::string& step, std::vector<std::string> args, int64_t total,
                 std::vector<std::string>* lines = nullptr) {
    args.insert(args.begin(), {summary.colmap, step});
    // Steps without a count (the model conversion) are quick and draw no bar.
    ProgressReporter progress("sfm " + step, total,
                              total > 0 ? options.progress : ProgressOptions{nullptr});
    const SubprocessResult r = RunSubprocess(args, log_path, [&](const std::string& line) {
      ParseProgress(line, &progress);
      if (lines) lines->push_back(line);
    });
    progress.Finish();
    if (r.exec_failed) fail(fmt::format("sfm: cannot run COLMAP ({})", summary.colmap));
    return r;
  };
  auto check = [&](const std::string& step, const SubprocessResult& r) {
    if (r.exit_code != 0) {
      fail(fmt::format("sfm: COLMAP {} failed (exit code {})", step, r.exit_code));
    }
  };
  // COLMAP puts the centre of the top-left pixel at (0.5, 0.5), OpenCV (and PERSEUS) at (0, 0).
  const std::string intrinsics = fmt::format("{:.10g},{:.10g},{:.10g},{:.10g}", cam.fx(), cam.fy(),
                                             cam.cx() + 0.5, cam.cy() + 0.5);
  {
    std::vector<std::string> a = {"--database_path",
                                  db,
                                  "--image_path",
                                  image_dir,
                                  "--ImageReader.single_camera",
                                  "1",
                                  "--ImageReader.camera_model",
                                  "PINHOLE",
                                  "--ImageReader.camera_params",
                                  intrinsics,
                                  "--SiftExtraction.use_gpu",
                                  "0",
                                  "--SiftExtraction.num_threads",
                                  nt,
                                  "--SiftExtraction.peak_threshold",
                                  fmt::format("{:g}", options.sift_peak_threshold),
                                  "--SiftExtraction.max_num_features",
                                  std::to_string(options.sift_max_features)};
    if (!all_valid) {
      a.push_back("--ImageReader.mask_path");
      a.push_back(mask_dir);
    }
    const SubprocessResult r = run("feature_extractor", a, summary.frames);
    check("feature_extractor", r);
    summary.s_features = r.seconds;
  }
  {
    SubprocessResult r;
    if (options.matcher == Matcher::kSequential) {
      r = run("sequential_matcher",
              {"--database_path", db, "--SiftMatching.use_gpu", "0", "--SiftMatching.num_threads",
               nt, "--SequentialMatching.overlap", std::to_string(options.overlap),
               "--SequentialMatching.loop_detection", "0"},
              summary.frames);
      check("sequential_matcher", r);
    } else {
      // COLMAP's default block of 50 images: (ceil(N / 50))² blocks.
      const int64_t blocks = (summary.frames + 49) / 50;
      r = run("exhaustive_matcher",
              {"--database_path", db, "--SiftMatching.use_gpu", "0", "--SiftMatching.num_threads",
               nt, "--ExhaustiveMatching.block_size", "50"},
              blocks * blocks);
      check("exhaustive_matcher", r);
    }
    summary.s_matching = r.seconds;
  }
  const std::string sparse = work + "/sparse";
  EnsureWritableDirectory(sparse);
  {
    std::vector<std::string> lines;
    const SubprocessResult r =
        run("mapper",
            {"--database_path", db, "--image_path", image_dir, "--output_path", sparse,
             "--Mapper.ba_refine_focal_length", "0", "--Mapper.ba_refine_principal_point", "0",
             "--Mapper.ba_refine_extra_params", "0", "--Mapper.num_threads", nt},
            summary.frames, &lines);
    summary.s_mapping = r.seconds;
    const bool no_pair = std::any_of(lines.begin(), lines.end(), [](const std::string& l) {
      return l.find("No good initial image pair found") != std::string::npos;
    });
    bool any_model = false;
    for (const auto& e : fs::directory_iterator(sparse, ec)) any_model |= e.is_directory();
    if (!any_model) {
      fail(no_pair ? "sfm: COLMAP mapper found no initial image pair and built no model (too few "
                     "SIFT features or matches in these frames)"
                   : fmt::format("sfm: COLMAP mapper built no model (exit code {})", r.exit_code));
    }
    check("mapper", r);
  }

  // --- The largest model, converted to text and read.
  Stopwatch conversion;
  ColmapModel model;
  {
    std::vector<std::string> dirs;
    for (const auto& e : fs::directory_iterator(sparse)) {
      if (e.is_directory()) dirs.push_back(e.path().filename().string());
    }
    std::sort(dirs.begin(), dirs.end(), NaturalLess);
    summary.models = static_cast<int>(dirs.size());
    for (const std::string& d : dirs) {
      const std::string txt = work + "/text/" + d;
      EnsureWritableDirectory(txt);
      const SubprocessResult r =
          run("model_converter",
              {"--input_path", sparse + "/" + d, "--output_path", txt, "--output_type", "TXT"}, 0);
      check("model_converter", r);
      ColmapModel m = ReadColmapTextModel(txt);
      if (m.images.size() > model.images.size()) model = std::move(m);
    }
  }
  std::vector<RegisteredFrame> registered;
  for (const auto& [id, im] : model.images) {
    auto it = frame_by_name.find(im.name);
    PERSEUS_CHECK(it != frame_by_name.end(),
                  "sfm: COLMAP's model has an image '{}' that was not given", im.name);
    registered.push_back({id, it->second, im.cam_from_world.Inverse()});
  }
  std::sort(registered.begin(), registered.end(),
            [](const RegisteredFrame& a, const RegisteredFrame& b) { return a.frame < b.frame; });
  summary.frames_registered = static_cast<int>(registered.size());
  {
    std::vector<bool> is_registered(frames.size(), false);
    for (const auto& r : registered) is_registered[r.frame] = true;
    for (size_t k = 0; k < frames.size(); ++k) {
      if (!is_registered[k]) summary.unregistered.push_back(frames[k].index);
    }
  }
  const int needed =
      static_cast<int>(std::ceil(options.min_registered_fraction * summary.frames - 1e-9));
  if (summary.frames_registered < needed || summary.frames_registered < 3) {
    fail(fmt::format(
        "sfm: COLMAP registered only {} of {} frames in its largest model ({} "
        "model(s)); at least {} are needed",
        summary.frames_registered, summary.frames, summary.models, std::max(needed, 3)));
  }

  // --- Points: colour from COLMAP, label by majority vote of the observing frames' masks.
  std::map<int64_t, const InputFrame*> frame_of_image;
  for (const auto& r : registered) frame_of_image[r.image_id] = &frames[r.frame];
  mapping::SegmentedMap map;
  {
    size_t track_sum = 0;
    double error_sum = 0;
    for (const auto& [id, p] : model.points) {
      std::map<uint8_t, int> votes;
      for (const auto& t : p.track) {
        const InputFrame* f = frame_of_image.at(t.image_id);
        if (f->labels.empty()) continue;
        const ColmapObservation& o = model.images.at(t.image_id).points2d[t.point2d_idx];
        const int u = static_cast<int>(std::floor(o.x));
        const int v = static_cast<int>(std::floor(o.y));
        if (u < 0 || v < 0 || u >= f->labels.cols || v >= f->labels.rows) continue;
        ++votes[f->labels.at<uint8_t>(v, u)];
      }
      uint8_t label = 0;
      int best = 0;
      for (const auto& [l, n] : votes) {
        if (n > best) {  // ties go to the lower label (background first)
          best = n;
          label = l;
        }
      }
      map.all.points.push_back(p.xyz.cast<float>());
      map.all.colors.push_back(p.color);
      map.all.labels.push_back(label);
      track_sum += p.track.size();
      error_sum += p.error;
      if (label > 0) {
        Color8 c(255, 0, 0);
        for (const auto& ci : classes) {
          if (ci.label == label) c = ci.color;
        }
        for (PointCloud* cloud : {&map.target, &map.per_class[label]}) {
          cloud->points.push_back(p.xyz.cast<float>());
          cloud->colors.push_back(c);
          cloud->labels.push_back(label);
        }
      }
    }
    if (!model.points.empty()) {
      summary.mean_track_length = static_cast<double>(track_sum) / model.points.size();
      summary.mean_reprojection_error_px = error_sum / model.points.size();
    }
  }

  // --- Registration to the robot (the pipeline's): everything into the base frame, in mm.
  Trajectory trajectory;
  for (const auto& r : registered) trajectory.Append(frames[r.frame].t_ns, r.world_from_cam);
  Sim3 out_from_colmap;
  summary.frame = "COLMAP (arbitrary units)";
  if (!options.robot_log.empty()) {
    summary.registration =
        registration::AlignTrajectoryToRobot(trajectory, robot, ee_from_cam, options.registration);
    out_from_colmap = summary.registration.base_from_slam;
    summary.registered = true;
    summary.metric = true;
    summary.frame = "robot base (mm)";
    mapping::TransformMap(out_from_colmap, &map);
    std::vector<StampedPose> poses = trajectory.poses();
    for (auto& p : poses) p.pose = out_from_colmap.TransformPose(p.pose);
    trajectory = Trajectory(std::move(poses));
    for (auto& r : registered) r.world_from_cam = out_from_colmap.TransformPose(r.world_from_cam);
    registration::WriteRegistrationYaml(staging + "/registration.yaml", summary.registration);
  }
  summary.points = map.all.size();
  summary.target_points = map.target.size();

  // --- Outputs.
  mapping::WriteSegmentedMap(staging, map, classes);
  WriteTum(staging + "/trajectory.tum", trajectory);
  {
    std::string text = "# frames COLMAP did not register: frame_index t_s image\n";
    for (size_t k = 0; k < frames.size(); ++k) {
      if (std::find(summary.unregistered.begin(), summary.unregistered.end(), frames[k].index) !=
          summary.unregistered.end()) {
        text += fmt::format("{} {} {}\n", frames[k].index, FormatNsAsSeconds(frames[k].t_ns),
                            frames[k].name);
      }
    }
    WriteTextFileAtomically(staging + "/unregistered.txt", text);
  }
  {
    // Every registered frame is a keyframe view; its depth map is the sparse depth of its own
    // observations (map units), splatted over a small disc, nearest wins.
    const double s = out_from_colmap.scale();
    const int rad = options.depth_splat_radius;
    std::vector<eval::KeyframeView> views;
    std::vector<int> indices;
    for (const auto& r : registered) {
      const InputFrame& f = frames[r.frame];
      const ColmapImage& im = model.images.at(r.image_id);
      cv::Mat depth(cam.height(), cam.width(), CV_32F, cv::Scalar(0));
      for (const ColmapObservation& o : im.points2d) {
        if (o.point3d_id < 0) continue;
        auto p = model.points.find(o.point3d_id);
        if (p == model.points.end()) continue;
        const double z = (im.cam_from_world * p->second.xyz).z() * s;
        if (!(z > 0)) continue;
        const int u0 = static_cast<int>(std::floor(o.x));
        const int v0 = static_cast<int>(std::floor(o.y));
        for (int v = std::max(0, v0 - rad); v <= std::min(cam.height() - 1, v0 + rad); ++v) {
          for (int u = std::max(0, u0 - rad); u <= std::min(cam.width() - 1, u0 + rad); ++u) {
            if ((u - u0) * (u - u0) + (v - v0) * (v - v0) > rad * rad) continue;
            float& d = depth.at<float>(v, u);
            if (d == 0 || z < d) d = static_cast<float>(z);
          }
        }
      }
      eval::KeyframeView view{f.t_ns, r.world_from_cam, cam, cv::Mat(), depth};
      view.mask =
          f.labels.empty() ? cv::Mat(cam.height(), cam.width(), CV_8U, cv::Scalar(0)) : f.labels;
      views.push_back(std::move(view));
      indices.push_back(static_cast<int>(f.index));
    }
    eval::WriteKeyframeViews(staging + "/keyframes", staging + "/masks", views, indices);
  }
  if (!options.gt_masks.empty()) {
    const std::string dir = staging + "/gt_masks";
    EnsureWritableDirectory(dir);
    for (const auto& r : registered) {
      const InputFrame& f = frames[r.frame];
      PERSEUS_CHECK(f.index < static_cast<int64_t>(gt_mask_files.size()),
                    "sfm: {} has no ground-truth mask for frame {}", options.gt_masks, f.index);
      const cv::Mat raw = cv::imread(gt_mask_files[f.index], cv::IMREAD_UNCHANGED);
      PERSEUS_CHECK(!raw.empty() && raw.type() == CV_8U, "sfm: {} is not an 8-bit label map",
                    gt_mask_files[f.index]);
      const std::string path = fmt::format("{}/{:06d}.png", dir, f.index);
      WriteFileAtomically(path, [&](const std::string& tmp) {
        PERSEUS_CHECK(cv::imwrite(tmp, pre.ProcessLabels(raw)), "sfm: cannot write {}", path);
      });
    }
  }
  summary.s_conversion = conversion.ElapsedSeconds();

  // Timing: the rows add up to the wall time so far, so eval's time per frame after the global
  // BA is SfM's whole time per frame.
  summary.wall_s = wall.ElapsedSeconds();
  summary.ms_per_frame = 1e3 * summary.wall_s / summary.frames;
  {
    const double known = summary.s_preprocess + summary.s_segmentation + summary.s_features +
                         summary.s_matching + summary.s_mapping + summary.s_conversion;
    std::string text = "frame,t_ns,phase,ms\n";
    for (const auto& row : timing_rows) text += row;
    text += fmt::format("-1,0,colmap_features,{:.4f}\n", summary.s_features * 1e3);
    text += fmt::format("-1,0,colmap_matching,{:.4f}\n", summary.s_matching * 1e3);
    text += fmt::format("-1,0,colmap_mapping,{:.4f}\n", summary.s_mapping * 1e3);
    text += fmt::format("-1,0,conversion,{:.4f}\n", summary.s_conversion * 1e3);
    text += fmt::format("-1,0,other,{:.4f}\n", std::max(0.0, summary.wall_s - known) * 1e3);
    WriteTextFileAtomically(staging + "/timing.csv", text);
  }
  summary.out_dir = output.target();

  nlohmann::json j;
  j["method"] = "SfM (COLMAP)";
  j["colmap"] = summary.colmap;
  j["matcher"] = MatcherName(options.matcher);
  j["overlap"] = options.overlap;
  j["every"] = options.source.every;
  j["frames"] = summary.frames;
  j["frames_registered"] = summary.frames_registered;
  j["unregistered"] = summary.unregistered;
  j["models"] = summary.models;
  j["points"] = summary.points;
  j["target_points"] = summary.target_points;
  j["mean_reprojection_error_px"] = summary.mean_reprojection_error_px;
  j["mean_track_length"] = summary.mean_track_length;
  j["wall_s"] = summary.wall_s;
  j["ms_per_frame"] = summary.ms_per_frame;
  j["s"] = {{"preprocess", summary.s_preprocess}, {"segmentation", summary.s_segmentation},
            {"features", summary.s_features},     {"matching", summary.s_matching},
            {"mapping", summary.s_mapping},       {"conversion", summary.s_conversion}};
  j["camera"] = {{"width", cam.width()}, {"height", cam.height()}, {"fx", cam.fx()},
                 {"fy", cam.fy()},       {"cx", cam.cx()},         {"cy", cam.cy()}};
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
  }
  if (summary.frames_registered < summary.frames) {
    summary.warnings.push_back(
        fmt::format("COLMAP did not register {} of {} frames (see "
                    "unregistered.txt)",
                    summary.frames - summary.frames_registered, summary.frames));
  }
  if (summary.models > 1) {
    summary.warnings.push_back(fmt::format(
        "COLMAP split the sequence into {} models; only the largest is used", summary.models));
  }
  j["warnings"] = summary.warnings;
  WriteTextFileAtomically(staging + "/summary.json", j.dump(2) + "\n");

  if (!options.keep_workspace) fs::remove_all(work, ec);
  output.Commit();
  for (const auto& w : summary.warnings) PERSEUS_LOG_WARN("{}", w);
  return summary;
}

std::string FormatSfmSummary(const SfmSummary& s) {
  std::string t;
  auto row = [&](const std::string& k, const std::string& v) {
    t += fmt::format("| {:<36} | {:>22} |\n", k, v);
  };
  t += fmt::format("| {:<36} | {:>22} |\n|{:-<38}|{:->24}|\n", "sfm summary (COLMAP)", "", "", "");
  row("frames registered / given", fmt::format("{} / {}", s.frames_registered, s.frames));
  row("models (largest used)", fmt::format("{}", s.models));
  row("points / target points", fmt::format("{} / {}", s.points, s.target_points));
  row("mean track length", fmt::format("{:.1f}", s.mean_track_length));
  row("mean reprojection error", fmt::format("{:.2f} px", s.mean_reprojection_error_px));
  row("map frame", s.frame);
  row("time per frame (whole SfM)", fmt::format("{:.1f} ms", s.ms_per_frame));
  row("  features / matching / mapping",
      fmt::format("{:.1f} / {:.1f} / {:.1f} s", s.s_features, s.s_matching, s.s_mapping));
  if (s.registered) {
    row("registration RMSE", fmt::format("{:.3f} mm, {:.2f}°", s.registration.position_rmse_mm,
                                         s.registration.rotation_rmse_deg));
    row("registration scale", fmt::format("{:.4f} mm/unit", s.registration.base_from_slam.scale()));
  }
  t += fmt::format("outputs in {}\n", s.out_dir);
  return t;
}

}  // namespace perseus::sfm

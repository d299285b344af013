#include "perseus/sim/dataset.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <sstream>

#include <unistd.h>

#include "perseus/camera/calibration_io.h"
#include "perseus/io/dataset.h"
#include "perseus/io/point_cloud_io.h"
#include "perseus/io/robot_log_io.h"
#include "perseus/io/trajectory_io.h"
#include "perseus/io/transform_io.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/logging.h"
#include "perseus/util/random.h"
#include "perseus/util/timer.h"

namespace perseus::sim {
namespace fs = std::filesystem;

namespace {

SE3 RandomRotation(Rng& rng) {
  Eigen::Quaterniond q(rng.Normal(), rng.Normal(), rng.Normal(), rng.Normal());
  return SE3(q.normalized(), Vec3::Zero());
}

SE3 SmallRotation(const Vec3& rotvec) {
  const double a = rotvec.norm();
  if (a < 1e-15) return SE3();
  return SE3(Eigen::Quaterniond(Eigen::AngleAxisd(a, rotvec / a)), Vec3::Zero());
}

std::string FrameName(int i, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%06d.%s", i, ext);
  return buf;
}

void EmitMatrix(YAML::Emitter& out, const std::string& key, const Eigen::Matrix4d& m) {
  out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int r = 0; r < 4; ++r) {
    out << YAML::Flow << YAML::BeginSeq;
    for (int c = 0; c < 4; ++c) out << m(r, c);
    out << YAML::EndSeq;
  }
  out << YAML::EndSeq;
}

void EmitCamera(YAML::Emitter& out, const std::string& key, const FisheyeCamera& cam) {
  out << YAML::Key << key << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "model" << YAML::Value << "fisheye";
  out << YAML::Key << "fx" << YAML::Value << cam.fx() << YAML::Key << "fy" << YAML::Value
      << cam.fy() << YAML::Key << "cx" << YAML::Value << cam.cx() << YAML::Key << "cy"
      << YAML::Value << cam.cy();
  out << YAML::Key << "distortion_coefficients" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < 4; ++i) out << cam.distortion()[i];
  out << YAML::EndSeq << YAML::EndMap;
}

}  // namespace

bool RobotOptions::Check() const {
  PERSEUS_CHECK(rate_hz > 0 && rate_hz <= 10000, "robot: rate_hz must be in (0, 10000], found {}",
                rate_hz);
  PERSEUS_CHECK(noise_translation_mm >= 0 && noise_rotation_deg >= 0,
                "robot: noise levels must be >= 0");
  PERSEUS_CHECK(max_clock_offset_ms >= 0, "robot: max_clock_offset_ms must be >= 0");
  return true;
}

bool SimulatorOptions::Check() const {
  PERSEUS_CHECK(frames >= 1 && frames <= 1000000, "simulate: --frames must be at least 1, found {}",
                frames);
  PERSEUS_CHECK(fps > 0 && fps <= 1000, "simulate: --fps must be in (0, 1000], found {}", fps);
  PERSEUS_CHECK(width >= 32 && height >= 32 && width <= 4096 && height <= 4096,
                "simulate: --size must be between 32x32 and 4096x4096 px, found {}x{}", width,
                height);
  PERSEUS_CHECK(mesh_spacing_mm >= 0.05 && mesh_spacing_mm <= 2.0,
                "simulate: mesh_spacing_mm must be in [0.05, 2], found {}", mesh_spacing_mm);
  PERSEUS_CHECK(speed_mm_s > 0 && speed_mm_s < 50, "simulate: speed_mm_s must be in (0, 50)");
  PERSEUS_CHECK(depth_png16_scale > 0, "simulate: depth_png16_scale must be > 0");
  PERSEUS_CHECK(calib_images >= 0 && calib_images <= 500,
                "simulate: calib_images must be in [0, 500], found {}", calib_images);
  board.Check();
  robot.Check();
  return true;
}

SimulatedSequence MakeSequence(const SimulatorOptions& options) {
  options.Check();
  SimulatedSequence seq;
  PhantomOptions po;
  po.kind = options.phantom;
  po.seed = options.seed;
  po.mesh_spacing_mm = options.mesh_spacing_mm;
  seq.phantom = MakePhantom(po);
  seq.camera = MakeEndoscopeCamera(options.width, options.height);
  seq.render = RenderOptionsForDifficulty(options.difficulty);
  seq.render.submerged = options.submerged;
  seq.render.scene_seed = MixSeed(options.seed, 0x5CE);
  if (options.motion_blur)
    seq.render.motion_blur_samples = std::max(3, seq.render.motion_blur_samples);

  ExplorationOptions eo;
  eo.duration_s = options.frames / options.fps;
  eo.speed_mm_s = options.speed_mm_s;
  eo.seed = MixSeed(options.seed, 0x7AA);
  {
    const SurfaceIndex surface(seq.phantom.vertices, seq.phantom.triangles);
    seq.path = MakeExplorationPath(seq.phantom, surface, eo);
  }
  for (int i = 0; i < options.frames; ++i) {
    const int64_t t_ns = static_cast<int64_t>(std::llround(i * 1e9 / options.fps));
    seq.frame_t_ns.push_back(t_ns);
    seq.ct_from_cam.Append(t_ns, seq.path.At(t_ns * 1e-9));
  }

  // The robot: a hidden hand-eye transform (camera ~150 mm along the shaft from the flange), an
  // unknown placement of the CT frame in the robot base, kinematic noise and a clock offset.
  Rng rng(MixSeed(options.seed, 0x20B07));
  seq.ee_from_cam =
      SE3(Eigen::Quaterniond(Eigen::AngleAxisd(rng.Uniform(-M_PI, M_PI), Vec3::UnitZ()) *
                             Eigen::AngleAxisd(rng.Uniform(-0.04, 0.04), Vec3::UnitX()) *
                             Eigen::AngleAxisd(rng.Uniform(-0.04, 0.04), Vec3::UnitY())),
          Vec3(rng.Uniform(-4, 4), rng.Uniform(-4, 4), rng.Uniform(145, 155)));
  seq.base_from_ct = RandomRotation(rng);
  seq.base_from_ct.translation() =
      Vec3(rng.Uniform(300, 500), rng.Uniform(-200, 200), rng.Uniform(100, 400));
  const double max_off = options.robot.max_clock_offset_ms;
  seq.clock_offset_ns = static_cast<int64_t>(std::llround(rng.Uniform(-max_off, max_off) * 1e6));
  const SE3 cam_from_ee = seq.ee_from_cam.Inverse();
  const int64_t period_ns = static_cast<int64_t>(std::llround(1e9 / options.robot.rate_hz));
  const int64_t cam_end_ns = seq.frame_t_ns.back();
  // Robot samples on its own clock, covering the camera's time span.
  const int64_t r0 = static_cast<int64_t>(
      std::floor(static_cast<double>(seq.clock_offset_ns) / period_ns) * period_ns);
  const double sigma_r = options.robot.noise_rotation_deg * M_PI / 180.0;
  for (int64_t tr = r0; tr <= cam_end_ns + seq.clock_offset_ns + period_ns; tr += period_ns) {
    const double t_cam_s = (tr - seq.clock_offset_ns) * 1e-9;
    SE3 pose = seq.base_from_ct * seq.path.At(t_cam_s) * cam_from_ee;
    const Vec3 dt = rng.NormalVector<3>(options.robot.noise_translation_mm);
    const Vec3 dr = rng.NormalVector<3>(sigma_r);
    // Joint noise shows at the flange: a small rotation about it and a small displacement.
    pose = pose * SmallRotation(dr);
    pose.translation() += dt;
    seq.base_from_ee.Append(tr, pose);
  }
  return seq;
}

DatasetSummary WriteDataset(const SimulatorOptions& options, const std::string& dir) {
  options.Check();
  PERSEUS_CHECK(!dir.empty(), "simulate: --out must name a folder");
  const Stopwatch watch;
  const fs::path out_path = fs::absolute(fs::path(dir)).lexically_normal();
  const fs::path target = out_path.filename().empty() ? out_path.parent_path() : out_path;
  PERSEUS_CHECK(options.overwrite || !fs::exists(target),
                "simulate: output folder {} already exists (pass --overwrite to replace it)",
                target.string());
  const fs::path parent = target.parent_path();
  EnsureWritableDirectory(parent.string());
  const fs::path tmp =
      parent / ("." + target.filename().string() + ".partial-" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  fs::create_directories(tmp / "rgb");
  fs::create_directories(tmp / "depth");
  fs::create_directories(tmp / "mask");

  DatasetSummary summary;
  try {
    const SimulatedSequence seq = MakeSequence(options);
    const Phantom& ph = seq.phantom;
    const Renderer renderer(ph, seq.camera, seq.render);
    const std::string t = tmp.string() + "/";

    WriteCameraCalibration(t + "camera.yaml", seq.camera, 0.0);
    // Under water the rays bend at the flat port; a camera calibrated with the board under water
    // (as for any submerged use) is the fisheye model of the refracted rays.
    const std::optional<FisheyeCamera> water_camera =
        options.submerged ? std::optional<FisheyeCamera>(EffectiveSubmergedCamera(
                                seq.camera, seq.render.water.refractive_index))
                          : std::nullopt;
    if (water_camera) WriteCameraCalibration(t + "camera_water.yaml", *water_camera, 0.0);
    WriteTum(t + "poses_gt.tum", seq.ct_from_cam);
    WriteRobotLog(t + "robot.csv", seq.base_from_ee);
    WriteTransformYaml(t + "handeye_gt.yaml", "ee_from_cam", seq.ee_from_cam.Matrix(),
                       {{"clock_offset_ns", static_cast<double>(seq.clock_offset_ns)}});
    {
      std::ostringstream ts;
      for (int64_t t_ns : seq.frame_t_ns) ts << t_ns << "\n";
      WriteTextFileAtomically(t + "timestamps.txt", ts.str());
    }
    // The "CT": every vertex of the mesh, and the target-labelled ones.
    {
      PointCloud all, target_cloud;
      for (size_t i = 0; i < ph.vertices.size(); ++i) {
        const Eigen::Vector3f c = ph.albedo[i] * 255.f;
        const Color8 rgb(static_cast<uint8_t>(std::lround(c.x())),
                         static_cast<uint8_t>(std::lround(c.y())),
                         static_cast<uint8_t>(std::lround(c.z())));
        for (PointCloud* cloud : {&all, &target_cloud}) {
          if (cloud == &target_cloud && ph.vertex_labels[i] == 0) continue;
          cloud->points.push_back(ph.vertices[i]);
          cloud->colors.push_back(rgb);
          cloud->labels.push_back(ph.vertex_labels[i]);
          cloud->normals.push_back(ph.normals[i]);
        }
      }
      WritePly(t + "ct_surface.ply", all);
      WritePly(t + "ct_target.ply", target_cloud);
    }
    // Fiducials: pairs of marks on the wall where the endoscope works, as a surgeon would place
    // them — each seen up close (within 20 mm, near the optical axis, not hidden
    // behind other tissue) in several frames of the sequence — 8–30 mm apart, as measured with
    // calipers.
    {
      Rng rng(MixSeed(options.seed, 0xF1D));
      std::ostringstream fcsv;
      fcsv << "id,x1_mm,y1_mm,z1_mm,x2_mm,y2_mm,z2_mm,distance_mm\n";
      constexpr double kFiducialRangeMm = 20.0;
      const double cos_max_angle = std::cos(40.0 * M_PI / 180.0);
      const int wanted_views = std::clamp(options.frames / 10, 1, 10);
      auto close_views = [&](const Vec3& p) {
        int n = 0;
        for (const StampedPose& sp : seq.ct_from_cam.poses()) {
          const Vec3 c = sp.pose.translation();
          const Vec3 d = p - c;
          const double r = d.norm();
          if (r > kFiducialRangeMm || r < 1e-6) continue;
          if (d.dot(sp.pose.rotation() * Vec3::UnitZ()) < r * cos_max_angle) continue;
          const RayHit h = renderer.surface().Intersect(c.cast<float>(), (d / r).cast<float>());
          if (h.valid && h.t < r - 0.2) continue;  // another wall in front of it
          ++n;
        }
        return n;
      };
      // A candidate mark: where a ray from a random frame's camera, within the view cone, first
      // meets the wall, if that is within range.
      const std::vector<StampedPose>& poses = seq.ct_from_cam.poses();
      auto candidate = [&]() -> std::optional<Vec3> {
        const SE3& pose =
            poses[static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(poses.size()) - 1))]
                .pose;
        const double cos_t = rng.Uniform(cos_max_angle, 1.0), phi = rng.Uniform(-M_PI, M_PI);
        const double sin_t = std::sqrt(1.0 - cos_t * cos_t);
        const Vec3 dir =
            pose.rotation() * Vec3(sin_t * std::cos(phi), sin_t * std::sin(phi), cos_t);
        const RayHit h =
            renderer.surface().Intersect(pose.translation().cast<float>(), dir.cast<float>());
        if (!h.valid || h.t > kFiducialRangeMm) return std::nullopt;
        return Vec3(pose.translation() + h.t * dir);
      };
      // A pool of candidate marks with the number of frames that see each up close.
      std::vector<std::pair<Vec3, int>> pool;
      for (int tries = 0; tries < 20000 && pool.size() < 200; ++tries) {
        if (const std::optional<Vec3> m = candidate()) pool.emplace_back(*m, close_views(*m));
      }
      PERSEUS_CHECK(pool.size() >= 2,
                    "simulate: the {} phantom's wall is nowhere within {} mm of the camera",
                    PhantomKindName(ph.kind), kFiducialRangeMm);
      auto pick = [&] {
        return pool[static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(pool.size()) - 1))];
      };
      for (int k = 0; k < 5; ++k) {
        // Of many candidate pairs, the first whose marks are both seen in wanted_views frames
        // (else the best seen).
        Vec3 a, b;
        int best = -1;
        for (int tries = 0; tries < 5000 && best < wanted_views; ++tries) {
          const auto [pa, va] = pick();
          const auto [pb, vb] = pick();
          if ((pa - pb).norm() < 8.0 || (pa - pb).norm() > 30.0) continue;
          if (std::min(va, vb) > best) {
            best = std::min(va, vb);
            a = pa;
            b = pb;
          }
        }
        PERSEUS_CHECK(best >= 0, "simulate: could not place fiducial pair {} on the {} phantom",
                      k + 1, PhantomKindName(ph.kind));
        char line[256];
        std::snprintf(line, sizeof(line), "%d,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", k + 1, a.x(),
                      a.y(), a.z(), b.x(), b.y(), b.z(), (a - b).norm());
        fcsv << line;
      }
      WriteTextFileAtomically(t + "fiducials.csv", fcsv.str());
    }
    // Checkerboard images through the same camera.
    if (options.calib_images > 0) {
      fs::create_directories(tmp / "calib");
      CheckerboardOptions bo = options.board;
      bo.images = options.calib_images;
      bo.seed = MixSeed(options.seed, 0xCA1);
      // Under water the board is too (a calibration made where the endoscope is used).
      const auto boards = RenderCheckerboards(water_camera ? *water_camera : seq.camera, bo,
                                              renderer.aperture_radius_px());
      std::ostringstream csv;
      csv << "image,tx_mm,ty_mm,tz_mm,qx,qy,qz,qw,blurred,partial\n";
      for (size_t i = 0; i < boards.size(); ++i) {
        const std::string name = FrameName(static_cast<int>(i), "png");
        PERSEUS_CHECK(cv::imwrite(t + "calib/" + name, boards[i].image),
                      "simulate: cannot write {}", t + "calib/" + name);
        const auto v = ToTum(boards[i].cam_from_board);
        char line[256];
        std::snprintf(line, sizeof(line), "%s,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%d,%d\n",
                      name.c_str(), v[0], v[1], v[2], v[3], v[4], v[5], v[6],
                      boards[i].blurred ? 1 : 0, boards[i].partial ? 1 : 0);
        csv << line;
      }
      WriteTextFileAtomically(t + "calib/cam_from_board.csv", csv.str());
      // The robot held the endoscope for these views (the hand-eye calibration sequence): the
      // board fixed somewhere in the robot base, base_from_ee = base_from_board ·
      // board_from_cam · cam_from_ee with the same kinematic noise, image k at k seconds on
      // the robot clock (calib/timestamps.txt).
      Rng rrng(MixSeed(options.seed, 0xCA1B07));
      SE3 base_from_board = RandomRotation(rrng);
      base_from_board.translation() =
          Vec3(rrng.Uniform(300, 500), rrng.Uniform(-200, 200), rrng.Uniform(0, 100));
      const SE3 cam_from_ee = seq.ee_from_cam.Inverse();
      const double sigma_r = options.robot.noise_rotation_deg * M_PI / 180.0;
      Trajectory calib_robot;
      std::vector<int64_t> calib_t;
      for (size_t i = 0; i < boards.size(); ++i) {
        const int64_t t_ns = static_cast<int64_t>(i) * 1'000'000'000LL;
        SE3 pose = base_from_board * boards[i].cam_from_board.Inverse() * cam_from_ee;
        pose = pose * SmallRotation(rrng.NormalVector<3>(sigma_r));
        pose.translation() += rrng.NormalVector<3>(options.robot.noise_translation_mm);
        calib_robot.Append(t_ns, pose);
        calib_t.push_back(t_ns);
      }
      WriteRobotLog(t + "calib/robot.csv", calib_robot);
      WriteTimestamps(t + "calib/timestamps.txt", calib_t);
    }

    // The frames.
    cv::VideoWriter video;
    if (options.video) {
      video.open(t + "video.mp4", cv::VideoWriter::fourcc('m', 'p', '4', 'v'), options.fps,
                 cv::Size(options.width, options.height));
      PERSEUS_CHECK(video.isOpened(), "simulate: cannot open a video writer for {}video.mp4", t);
    }
    ProgressReporter progress("simulate", options.frames, options.progress);
    const double half_shutter = 0.25 / options.fps;
    for (int i = 0; i < options.frames; ++i) {
      if (options.cancel != nullptr && options.cancel->load()) {
        PERSEUS_THROW_INPUT("simulate: interrupted after {} of {} frames; nothing was written", i,
                            options.frames);
      }
      const double t_s = seq.frame_t_ns[i] * 1e-9;
      std::vector<SE3> shutter;
      if (seq.render.motion_blur_samples > 1) {
        // Extra poses spread evenly over the shutter, either side of the frame's own pose.
        const int m = seq.render.motion_blur_samples - 1;
        for (int k = 0; k < m; ++k) {
          const double u = m == 1 ? 1.0 : -1.0 + 2.0 * k / (m - 1);
          shutter.push_back(seq.path.At(t_s + u * half_shutter));
        }
      }
      const RenderedFrame f = renderer.Render(seq.ct_from_cam.poses()[i].pose,
                                              MixSeed(options.seed, 1000 + i), t_s, shutter);
      PERSEUS_CHECK(cv::imwrite(t + "rgb/" + FrameName(i, "png"), f.image),
                    "simulate: cannot write rgb/{}", FrameName(i, "png"));
      if (options.depth_png16) {
        cv::Mat d16;
        f.depth.convertTo(d16, CV_16U, 1.0 / options.depth_png16_scale);
        PERSEUS_CHECK(cv::imwrite(t + "depth/" + FrameName(i, "png"), d16),
                      "simulate: cannot write depth/{}", FrameName(i, "png"));
      } else {
        PERSEUS_CHECK(cv::imwrite(t + "depth/" + FrameName(i, "tiff"), f.depth),
                      "simulate: cannot write depth/{}", FrameName(i, "tiff"));
      }
      PERSEUS_CHECK(cv::imwrite(t + "mask/" + FrameName(i, "png"), f.labels),
                    "simulate: cannot write mask/{}", FrameName(i, "png"));
      if (video.isOpened()) video.write(f.image);
      progress.Increment();
    }
    if (video.isOpened()) video.release();
    progress.Finish();

    // meta.yaml: everything needed to interpret (and reproduce) the dataset.
    {
      YAML::Emitter m;
      m.SetDoublePrecision(12);
      m << YAML::BeginMap;
      m << YAML::Key << "generator" << YAML::Value << "perseus simulate";
      m << YAML::Key << "simulator_version" << YAML::Value << kSimulatorVersion;
      m << YAML::Key << "phantom" << YAML::Value << PhantomKindName(ph.kind);
      m << YAML::Key << "seed" << YAML::Value << options.seed;
      m << YAML::Key << "units" << YAML::Value << "mm";
      m << YAML::Key << "frames" << YAML::Value << options.frames;
      m << YAML::Key << "fps" << YAML::Value << options.fps;
      m << YAML::Key << "image_width" << YAML::Value << options.width;
      m << YAML::Key << "image_height" << YAML::Value << options.height;
      m << YAML::Key << "difficulty" << YAML::Value << DifficultyName(options.difficulty);
      m << YAML::Key << "submerged" << YAML::Value << options.submerged;
      m << YAML::Key << "video" << YAML::Value << options.video;
      m << YAML::Key << "frames_format" << YAML::Value << "rgb/NNNNNN.png (BGR 8-bit)";
      m << YAML::Key << "depth_format" << YAML::Value
        << (options.depth_png16 ? "depth/NNNNNN.png uint16" : "depth/NNNNNN.tiff float32 mm");
      m << YAML::Key << "depth_scale_mm" << YAML::Value
        << (options.depth_png16 ? options.depth_png16_scale : 1.0);
      m << YAML::Key << "depth_meaning" << YAML::Value
        << "z of the surface point in the camera frame; 0 = no surface or outside the aperture";
      m << YAML::Key << "mask_format" << YAML::Value << "mask/NNNNNN.png uint8 labels";
      m << YAML::Key << "labels" << YAML::Value << YAML::BeginMap;
      for (size_t i = 0; i < ph.label_names.size(); ++i) {
        m << YAML::Key << static_cast<int>(i) << YAML::Value << ph.label_names[i];
      }
      m << YAML::EndMap;
      m << YAML::Key << "target_labels" << YAML::Value << YAML::Flow << YAML::BeginSeq;
      for (size_t i = 1; i < ph.label_names.size(); ++i) m << static_cast<int>(i);
      m << YAML::EndSeq;
      m << YAML::Key << "phantom_parameters" << YAML::Value << YAML::BeginMap;
      for (const auto& [k, v] : ph.parameters) m << YAML::Key << k << YAML::Value << v;
      m << YAML::Key << "mesh_spacing_mm" << YAML::Value << options.mesh_spacing_mm;
      m << YAML::Key << "mesh_vertices" << YAML::Value << ph.vertices.size();
      m << YAML::Key << "mesh_triangles" << YAML::Value << ph.triangles.size();
      m << YAML::EndMap;
      m << YAML::Key << "poses" << YAML::Value << "poses_gt.tum = ct_from_cam";
      m << YAML::Key << "trajectory" << YAML::Value << YAML::BeginMap;
      m << YAML::Key << "speed_mm_s" << YAML::Value << options.speed_mm_s;
      m << YAML::Key << "path_length_mm" << YAML::Value << seq.ct_from_cam.PathLength();
      m << YAML::Key << "min_wall_clearance_mm" << YAML::Value << seq.path.min_clearance_mm();
      m << YAML::EndMap;
      const RenderOptions& r = seq.render;
      m << YAML::Key << "rendering" << YAML::Value << YAML::BeginMap;
      m << YAML::Key << "field_of_view_deg" << YAML::Value << 120.0;
      m << YAML::Key << "aperture_radius_px" << YAML::Value << renderer.aperture_radius_px();
      m << YAML::Key << "texture_contrast" << YAML::Value << r.texture_contrast;
      m << YAML::Key << "specular" << YAML::Value << r.specular;
      m << YAML::Key << "shininess" << YAML::Value << r.shininess;
      m << YAML::Key << "vignetting" << YAML::Value << r.vignetting;
      m << YAML::Key << "defocus_sigma_px" << YAML::Value
        << r.defocus_sigma_px * options.width / 640.0;
      m << YAML::Key << "shot_noise" << YAML::Value << r.shot_noise;
      m << YAML::Key << "read_noise" << YAML::Value << r.read_noise;
      m << YAML::Key << "jpeg_quality" << YAML::Value << r.jpeg_quality;
      m << YAML::Key << "motion_blur_samples" << YAML::Value << r.motion_blur_samples;
      m << YAML::Key << "light" << YAML::Value << "point light at the camera centre, 1/d^2";
      m << YAML::EndMap;
      if (options.submerged) {
        const FisheyeCamera eff = EffectiveSubmergedCamera(seq.camera, r.water.refractive_index);
        m << YAML::Key << "water" << YAML::Value << YAML::BeginMap;
        m << YAML::Key << "refractive_index" << YAML::Value << r.water.refractive_index;
        m << YAML::Key << "attenuation_per_mm_rgb" << YAML::Value << YAML::Flow << YAML::BeginSeq
          << r.water.attenuation_per_mm.x() << r.water.attenuation_per_mm.y()
          << r.water.attenuation_per_mm.z() << YAML::EndSeq;
        m << YAML::Key << "haze" << YAML::Value << r.water.haze;
        m << YAML::Key << "particles" << YAML::Value << r.water.particles;
        m << YAML::Key << "note" << YAML::Value
          << "camera.yaml is the in-air calibration; under the flat port the rays follow "
             "effective_camera (fitted), also written as camera_water.yaml (what a calibration "
             "with the board under water gives; calib/ is rendered through it)";
        EmitCamera(m, "effective_camera", eff);
        m << YAML::EndMap;
      }
      const CheckerboardOptions& b = options.board;
      m << YAML::Key << "calibration_board" << YAML::Value << YAML::BeginMap;
      m << YAML::Key << "images" << YAML::Value << options.calib_images;
      m << YAML::Key << "inner_corners_cols" << YAML::Value << b.cols;
      m << YAML::Key << "inner_corners_rows" << YAML::Value << b.rows;
      m << YAML::Key << "square_mm" << YAML::Value << b.square_mm;
      m << YAML::Key << "poses" << YAML::Value << "calib/cam_from_board.csv";
      m << YAML::Key << "robot_log" << YAML::Value
        << "calib/robot.csv = base_from_ee at each view (t_ns = k s, calib/timestamps.txt)";
      m << YAML::EndMap;
      m << YAML::Key << "robot" << YAML::Value << YAML::BeginMap;
      m << YAML::Key << "log" << YAML::Value << "robot.csv = base_from_ee on the robot clock";
      m << YAML::Key << "rate_hz" << YAML::Value << options.robot.rate_hz;
      m << YAML::Key << "clock_offset_ns" << YAML::Value << seq.clock_offset_ns;
      m << YAML::Key << "clock_offset_meaning" << YAML::Value << "t_robot = t_camera + offset";
      m << YAML::Key << "noise_translation_mm_per_axis" << YAML::Value
        << options.robot.noise_translation_mm;
      m << YAML::Key << "noise_rotation_deg_per_axis" << YAML::Value
        << options.robot.noise_rotation_deg;
      EmitMatrix(m, "base_from_ct", seq.base_from_ct.Matrix());
      EmitMatrix(m, "ee_from_cam", seq.ee_from_cam.Matrix());
      m << YAML::EndMap;
      m << YAML::EndMap;
      WriteTextFileAtomically(t + "meta.yaml", std::string(m.c_str()) + "\n");
    }
    summary.frames = options.frames;
    summary.min_clearance_mm = seq.path.min_clearance_mm();
    summary.path_length_mm = seq.ct_from_cam.PathLength();
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
  // Publish: rename the finished folder into place (replacing an old one if asked to).
  std::error_code ec;
  if (fs::exists(target)) {
    const fs::path old =
        parent / ("." + target.filename().string() + ".old-" + std::to_string(::getpid()));
    fs::rename(target, old, ec);
    PERSEUS_CHECK(!ec, "simulate: cannot replace {}: {}", target.string(), ec.message());
    fs::remove_all(old, ec);
  }
  fs::rename(tmp, target, ec);
  PERSEUS_CHECK(!ec, "simulate: cannot move the dataset into {}: {}", target.string(),
                ec.message());
  summary.dir = target.string();
  summary.seconds = watch.ElapsedSeconds();
  return summary;
}

}  // namespace perseus::sim

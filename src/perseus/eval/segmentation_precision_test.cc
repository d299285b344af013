#include "perseus/eval/segmentation_precision.h"

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "perseus/eval/keyframe_views_io.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/testing.h"

namespace perseus::eval {
namespace {

// A scene with exact ground truth: the plane z = 60 mm (world frame) carrying a target disc of
// radius 18 mm around (0, 0, 60), seen by keyframes near the origin looking along +z.
constexpr double kPlaneZ = 60.0;
constexpr double kDiscRadius = 18.0;

// Masks are quantised to pixels, so a point within about half a pixel of the mask's border can
// land on the outer side in another view: the loss scales as 1 / (target radius in px). At 300 px
// (this camera) it is well under 0.1%; at 150 px it is already about 0.12%.
PinholeCamera Camera() { return PinholeCamera(1280, 960, 1000, 1000, 639.5, 479.5); }

SE3 KeyframePose(int k) {
  const double a = k * 1.3;
  const Vec3 c(5 * std::cos(a), 4 * std::sin(a), 2.0 * k);
  // Look at the disc centre.
  const Vec3 z = (Vec3(0, 0, kPlaneZ) - c).normalized();
  const Vec3 x = Vec3::UnitY().cross(z).normalized();
  Mat3 R;
  R << x, z.cross(x), z;
  return SE3(Eigen::Quaterniond(R), c);
}

// The ground-truth mask and depth of a keyframe, ray-cast through every pixel centre.
KeyframeView Render(int k, const SE3& world_from_cam) {
  const PinholeCamera cam = Camera();
  cv::Mat mask(cam.height(), cam.width(), CV_8U, cv::Scalar(0));
  cv::Mat depth(cam.height(), cam.width(), CV_32F, cv::Scalar(0));
  const Mat3 R = world_from_cam.rotation_matrix();
  const Vec3 c = world_from_cam.translation();
  for (int v = 0; v < cam.height(); ++v) {
    for (int u = 0; u < cam.width(); ++u) {
      Vec3 ray;
      cam.Unproject(Vec2(u, v), &ray);
      const Vec3 dir = R * ray;
      const double s = (kPlaneZ - c.z()) / dir.z();
      const Vec3 hit = c + s * dir;
      depth.at<float>(v, u) = static_cast<float>(s * ray.z());
      if (hit.head<2>().norm() < kDiscRadius) mask.at<uint8_t>(v, u) = 1;
    }
  }
  return KeyframeView{k * 100'000'000LL, world_from_cam, cam, mask, depth};
}

std::vector<KeyframeView> GroundTruthViews(int n) {
  std::vector<KeyframeView> views;
  for (int k = 0; k < n; ++k) views.push_back(Render(k, KeyframePose(k)));
  return views;
}

// The target cloud a perfect map would hold: every 4th masked pixel of every keyframe,
// back-projected with its true depth and pose.
PointCloud TargetFromMasks(const std::vector<KeyframeView>& views) {
  PointCloud c;
  for (const auto& kf : views) {
    for (int v = 0; v < kf.mask.rows; v += 4) {
      for (int u = 0; u < kf.mask.cols; u += 4) {
        if (!kf.mask.at<uint8_t>(v, u)) continue;
        Vec3 ray;
        kf.camera.Unproject(Vec2(u, v), &ray);
        const Vec3 p = ray / ray.z() * kf.depth.at<float>(v, u);
        c.points.push_back((kf.world_from_cam * p).cast<float>());
      }
    }
  }
  return c;
}

TEST(SegmentationPrecision, DefaultOptionsAreValid) {
  EXPECT_TRUE(SegmentationPrecisionOptions().Check());
}

TEST(SegmentationPrecision, GroundTruthCloudIsPreciseAndPerturbedPosesAreNot) {
  const std::vector<KeyframeView> views = GroundTruthViews(6);
  const PointCloud target = TargetFromMasks(views);
  const SegmentationPrecision exact = ComputeSegmentationPrecision(target, views);
  EXPECT_GE(exact.precision, 0.999) << exact.inside << " / " << exact.counted;
  EXPECT_EQ(exact.per_keyframe.size(), 6u);
  EXPECT_EQ(exact.points_never_seen, 0);
  EXPECT_EQ(exact.occluded, 0);

  // Estimated poses off by a growing rotation: the precision drops, and monotonically.
  double last = exact.precision;
  for (double deg : {0.5, 1.5, 4.0}) {
    std::vector<KeyframeView> perturbed = views;
    for (size_t k = 0; k < perturbed.size(); ++k) {
      const Vec3 axis = Vec3(std::cos(k * 2.0), std::sin(k * 2.0), 0.3).normalized();
      perturbed[k].world_from_cam =
          perturbed[k].world_from_cam *
          SE3(Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180, axis)), Vec3::Zero());
    }
    const double p = ComputeSegmentationPrecision(target, perturbed).precision;
    EXPECT_LT(p, last) << deg << "°";
    last = p;
  }
  EXPECT_LT(last, 0.9);
}

TEST(SegmentationPrecision, OccludedPointsAreDroppedWithADepthMap) {
  std::vector<KeyframeView> views = GroundTruthViews(2);
  PointCloud target = TargetFromMasks(views);
  const size_t n_true = target.size();
  // Points far behind the plane and outside the disc's silhouette: hidden by the wall.
  for (int i = 0; i < 1000; ++i) target.points.emplace_back(40.0f + 0.01f * i, 10.0f, 2 * kPlaneZ);
  const SegmentationPrecision with_depth = ComputeSegmentationPrecision(target, views);
  EXPECT_GE(with_depth.precision, 0.999);
  EXPECT_EQ(with_depth.occluded, 2000);
  EXPECT_EQ(with_depth.points_never_seen, 1000);
  // Without depth they count, and as misses.
  for (auto& v : views) v.depth.release();
  const SegmentationPrecision without = ComputeSegmentationPrecision(target, views);
  EXPECT_EQ(without.occluded, 0);
  EXPECT_EQ(without.counted, with_depth.counted + 2000);
  EXPECT_LT(without.precision, 1.0 - 1000.0 / (n_true + 1000.0))
      << n_true << " " << with_depth.counted << " " << without.counted << " " << without.inside;
}

TEST(SegmentationPrecision, TargetLabelsSelectTheClasses) {
  std::vector<KeyframeView> views = GroundTruthViews(1);
  const PointCloud target = TargetFromMasks(views);
  SegmentationPrecisionOptions options;
  options.target_labels = {2};  // the mask only holds label 1
  EXPECT_EQ(ComputeSegmentationPrecision(target, views, options).precision, 0.0);
  options.target_labels = {1, 2};
  EXPECT_GE(ComputeSegmentationPrecision(target, views, options).precision, 0.999);
}

TEST(SegmentationPrecision, BadInputsAreClearErrors) {
  std::vector<KeyframeView> views = GroundTruthViews(1);
  const PointCloud target = TargetFromMasks(views);
  EXPECT_THROW(ComputeSegmentationPrecision(PointCloud(), views), InputError);
  EXPECT_THROW(ComputeSegmentationPrecision(target, {}), InputError);
  std::vector<KeyframeView> bad = views;
  bad[0].mask = cv::Mat(10, 10, CV_8U, cv::Scalar(0));
  EXPECT_THROW(ComputeSegmentationPrecision(target, bad), InputError);
  // A cloud that projects into no keyframe (e.g. placed in the CT frame by mistake).
  PointCloud behind;
  behind.points.emplace_back(0, 0, -100);
  EXPECT_THROW(ComputeSegmentationPrecision(behind, views), InputError);
}

TEST(KeyframeViewsIo, RoundTrip) {
  const std::vector<KeyframeView> views = GroundTruthViews(2);
  const std::string dir = testing::TempDir();
  WriteKeyframeViews(dir, dir + "/masks", views, {3, 17});
  EXPECT_EQ(FindKeyframesFolder(dir), dir);
  const std::vector<KeyframeView> back = ReadKeyframeViews(dir, "");
  ASSERT_EQ(back.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(back[k].t_ns, views[k].t_ns);
    EXPECT_LT((back[k].world_from_cam.Matrix() - views[k].world_from_cam.Matrix()).norm(), 1e-12);
    EXPECT_EQ(back[k].camera.fx(), views[k].camera.fx());
    EXPECT_EQ(cv::norm(back[k].mask, views[k].mask, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(back[k].depth, views[k].depth, cv::NORM_INF), 0.0);
  }
  const PointCloud target = TargetFromMasks(views);
  EXPECT_DOUBLE_EQ(ComputeSegmentationPrecision(target, back).precision,
                   ComputeSegmentationPrecision(target, views).precision);
  // A missing mask names the file.
  std::filesystem::remove(dir + "/masks/000017.png");
  try {
    ReadKeyframeViews(dir, dir + "/masks");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("000017.png"), std::string::npos) << e.what();
  }
}

TEST(KeyframeViewsIo, ReadsThePerseusRunFormat) {
  // keyframes.json as `perseus run` writes it: one camera for all, TUM-order poses, inverse depth
  // on the SLAM grid (here 1/8 of the image), masks by frame index.
  const std::vector<KeyframeView> views = GroundTruthViews(2);
  const std::string dir = testing::TempDir();
  std::filesystem::create_directories(dir + "/keyframes");
  std::filesystem::create_directories(dir + "/masks");
  nlohmann::json root;
  root["format"] = "perseus-keyframes-1";
  const PinholeCamera cam = Camera();
  root["camera"] = {{"width", cam.width()}, {"height", cam.height()}, {"fx", cam.fx()},
                    {"fy", cam.fy()},       {"cx", cam.cx()},         {"cy", cam.cy()}};
  for (int k = 0; k < 2; ++k) {
    const SE3& T = views[k].world_from_cam;
    const auto& q = T.rotation();
    cv::Mat inv;
    cv::resize(views[k].depth, inv, cv::Size(cam.width() / 8, cam.height() / 8), 0, 0,
               cv::INTER_NEAREST);
    inv = 1.0 / inv;
    const std::string inv_name = fmt::format("keyframes/{:06d}_inv_depth.tiff", k);
    ASSERT_TRUE(cv::imwrite(dir + "/" + inv_name, inv));
    ASSERT_TRUE(cv::imwrite(dir + fmt::format("/masks/{:06d}.png", 10 + k), views[k].mask));
    root["keyframes"].push_back({{"index", k},
                                 {"frame_index", 10 + k},
                                 {"t_ns", views[k].t_ns},
                                 {"world_from_cam",
                                  {T.translation().x(), T.translation().y(), T.translation().z(),
                                   q.x(), q.y(), q.z(), q.w()}},
                                 {"inv_depth", inv_name}});
  }
  WriteTextFileAtomically(dir + "/keyframes.json", root.dump(2));
  const std::vector<KeyframeView> back = ReadKeyframeViews(FindKeyframesFolder(dir), "");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_LT((back[1].world_from_cam.Matrix() - views[1].world_from_cam.Matrix()).norm(), 1e-9);
  EXPECT_EQ(back[1].depth.size(), views[1].mask.size());
  const PointCloud target = TargetFromMasks(views);
  const SegmentationPrecision p = ComputeSegmentationPrecision(target, back);
  EXPECT_GE(p.precision, 0.999);
  EXPECT_EQ(p.occluded, 0);  // the coarse grid depth is within the 5% tolerance on a plane
}

}  // namespace
}  // namespace perseus::eval

#include "perseus/pipeline/fiducials.h"

#include <cmath>
#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "perseus/eval/keyframe_views_io.h"
#include "perseus/geometry/sim3.h"
#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/testing.h"

namespace perseus::pipeline {
namespace {

using ::testing::HasSubstr;

// A flat wall at z = 20 mm (CT frame) seen head-on by cameras on the z axis; the map is the CT
// frame under a similarity `map_from_ct` (its scale is what the fiducials must measure). Each
// camera sits `distance` mm from the wall and its depth map is the true depth times `bias`.
class FiducialScaleTest : public ::testing::Test {
 protected:
  struct View {
    double distance;
    double bias;
    double right_bias = 0;  // > 0: the depth of the image's right half is off by this instead
  };

  void WriteRun(const std::vector<View>& views) {
    run_dir_ = testing::TempDir() + "/run";
    std::filesystem::remove_all(run_dir_);
    std::vector<eval::KeyframeView> kfs;
    std::vector<int> indices;
    std::vector<StampedPose> gt;
    for (size_t k = 0; k < views.size(); ++k) {
      const int64_t t_ns = static_cast<int64_t>(k) * 100000000;
      const SE3 ct_from_cam(Mat3::Identity(), Vec3(0.3 * k, 0, 20.0 - views[k].distance));
      gt.push_back({t_ns, ct_from_cam});
      cv::Mat depth(camera_.height(), camera_.width(), CV_32F,
                    cv::Scalar(map_from_ct_.scale() * views[k].distance * views[k].bias));
      if (views[k].right_bias > 0)
        depth.colRange(camera_.width() / 2, camera_.width())
            .setTo(map_from_ct_.scale() * views[k].distance * views[k].right_bias);
      kfs.push_back({t_ns, map_from_ct_.TransformPose(ct_from_cam), camera_,
                     cv::Mat(camera_.height(), camera_.width(), CV_8U, cv::Scalar(0)), depth});
      indices.push_back(static_cast<int>(k));
    }
    eval::WriteKeyframeViews(run_dir_ + "/keyframes", run_dir_ + "/masks", kfs, indices);
    ct_from_cam_ = Trajectory(std::move(gt));
  }

  const PinholeCamera camera_{128, 128, 100, 100, 63.5, 63.5};
  const Sim3 map_from_ct_{1.02,
                          Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized())),
                          Vec3(100, -50, 30)};
  // Two marks 10.2 mm apart on the wall, and one behind every camera.
  const std::vector<Fiducial> fiducials_{{1, Vec3(-5, 1, 20), Vec3(5, -1, 20), std::sqrt(104.0)},
                                         {2, Vec3(-5, 1, 20), Vec3(0, 0, -40), 60.0}};
  std::string run_dir_;
  Trajectory ct_from_cam_;
};

TEST_F(FiducialScaleTest, MeasuresTheMapsScaleFromExactDepth) {
  WriteRun({{8, 1.0}, {10, 1.0}, {14, 1.0}});
  const FiducialScale s = MeasureFiducialScale(run_dir_, fiducials_, ct_from_cam_);
  ASSERT_EQ(s.pairs.size(), 2u);
  EXPECT_EQ(s.measured, 1);  // the mark behind the cameras is never seen
  EXPECT_EQ(s.pairs[0].views_a, 3);
  EXPECT_EQ(s.pairs[0].views_b, 3);
  EXPECT_EQ(s.pairs[1].views_b, 0);
  EXPECT_EQ(s.pairs[1].estimated_mm, 0.0);
  EXPECT_NEAR(s.mean_ratio, 1.02, 1e-4);
  EXPECT_NEAR(s.mean_abs_error_pct, 2.0, 1e-2);
  // With the true depth (mm) and exact poses the ratio is 1 whatever the map's scale: the distance
  // between two marks that one view sees comes from its depth.
  EXPECT_NEAR(s.mean_ratio_true_depth, 1.0, 1e-4);
  EXPECT_EQ(s.ratio_sd, 0.0);  // one pair: no spread to speak of
  EXPECT_EQ(s.ratio_standard_error(), 0.0);
}

// A depth 10% short everywhere shrinks the measured distance by 10%; with the true depth at the
// marks the same (exact) poses measure it exactly, which says the error is the depth's.
TEST_F(FiducialScaleTest, TheTrueDepthSeparatesTheDepthsErrorFromThePoses) {
  WriteRun({{8, 0.9}, {10, 0.9}, {14, 0.9}});
  const FiducialScale s = MeasureFiducialScale(run_dir_, fiducials_, ct_from_cam_);
  ASSERT_EQ(s.measured, 1);
  EXPECT_NEAR(s.mean_ratio, 0.9 * 1.02, 1e-3);
  EXPECT_NEAR(s.mean_ratio_true_depth, 1.0, 1e-4);
  EXPECT_NEAR(s.pairs[0].estimated_true_depth_mm, std::sqrt(104.0), 1e-3);
}

// Two pairs, one in each half of the image, where the depth is right and 10% short: ratios 1.02
// and 0.918, their sample standard deviation |r₁ − r₂| / √2 and its standard error sd / √2.
TEST_F(FiducialScaleTest, ReportsTheSpreadOverThePairs) {
  WriteRun({{10, 1.0, 0.9}, {10, 1.0, 0.9}});
  const std::vector<Fiducial> halves{{1, Vec3(-4, 1, 20), Vec3(-2, -2, 20), std::sqrt(13.0)},
                                     {2, Vec3(2.5, 1, 20), Vec3(4, -2, 20), std::sqrt(11.25)}};
  const FiducialScale s = MeasureFiducialScale(run_dir_, halves, ct_from_cam_);
  ASSERT_EQ(s.measured, 2);
  const double r1 = 1.02, r2 = 0.9 * 1.02;
  EXPECT_NEAR(s.pairs[0].estimated_mm / s.pairs[0].true_mm, r1, 1e-3);
  EXPECT_NEAR(s.pairs[1].estimated_mm / s.pairs[1].true_mm, r2, 1e-3);
  EXPECT_NEAR(s.mean_ratio, (r1 + r2) / 2, 1e-3);
  EXPECT_NEAR(s.ratio_sd, (r1 - r2) / std::sqrt(2.0), 1e-3);
  EXPECT_NEAR(s.ratio_standard_error(), (r1 - r2) / 2, 1e-3);
  EXPECT_NEAR(s.mean_ratio_true_depth, 1.0, 1e-4);
}

// A depth 20% short shrinks what a view sees of the marks by 20%; views weigh 1 / depth², so two
// close exact views outweigh four distant biased ones (an unweighted mean would give ~0.89).
TEST_F(FiducialScaleTest, CloseViewsOutweighDistantOnes) {
  WriteRun({{8, 1.0}, {9, 1.0}, {28, 0.8}, {29, 0.8}, {30, 0.8}, {31, 0.8}});
  const FiducialScale s = MeasureFiducialScale(run_dir_, fiducials_, ct_from_cam_);
  ASSERT_EQ(s.measured, 1);
  double w_close = 0, w_far = 0;
  for (double d : {8.0, 9.0}) w_close += 1 / (d * d);
  for (double d : {28.0, 29.0, 30.0, 31.0}) w_far += 1 / (0.64 * d * d);
  const double expected = (w_close + 0.8 * w_far) / (w_close + w_far);
  EXPECT_NEAR(s.mean_ratio / 1.02, expected, 1e-3);
  EXPECT_GT(s.mean_ratio / 1.02, 0.95);
}

TEST(ReadFiducials, MalformedFilesNameTheFileAndLine) {
  const std::string path = testing::TempDir() + "/fiducials.csv";
  auto error_of = [&](const std::string& text) {
    WriteTextFileAtomically(path, text);
    try {
      ReadFiducials(path);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string header = "id,x1_mm,y1_mm,z1_mm,x2_mm,y2_mm,z2_mm,distance_mm\n";
  EXPECT_THAT(error_of("a,b,c\n1,0,0,0,1,0,0,1\n"),
              ::testing::AllOf(HasSubstr(path), HasSubstr("line 1: expected the header")));
  EXPECT_THAT(error_of(header + "1,0,0,0,1,0,0\n"),
              HasSubstr("line 2: expected 8 columns, found 7"));
  EXPECT_THAT(error_of(header + "1,0,0,zero,1,0,0,1\n"),
              HasSubstr("line 2: 'zero' is not a number"));
  EXPECT_THAT(error_of(header + "1,0,0,0,1,0,0,1\n2,0,0,0,0,0,0,0\n"),
              HasSubstr("line 3: distance_mm must be positive"));
  EXPECT_THAT(error_of(header), HasSubstr("no fiducials"));
  WriteTextFileAtomically(path, header + "7,1,2,3,4,5,6,5.196\n\n");
  const std::vector<Fiducial> f = ReadFiducials(path);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].id, 7);
  EXPECT_EQ(f[0].b_ct, Vec3(4, 5, 6));
  EXPECT_DOUBLE_EQ(f[0].distance_mm, 5.196);
}

}  // namespace
}  // namespace perseus::pipeline

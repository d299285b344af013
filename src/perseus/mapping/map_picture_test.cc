#include "perseus/mapping/map_picture.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "perseus/util/check.h"

namespace perseus::mapping {
namespace {

const cv::Vec3b kWhite(255, 255, 255);
const Color8 kTumour(0, 200, 0);  // RGB

// An elliptic tube along x (40 units long, half-axes 6 in y and 4 in z) in gray, with a target
// patch on its +z side around x = 10.
SegmentedMap TubeMap() {
  SegmentedMap map;
  for (int i = 0; i <= 400; ++i) {
    for (int k = 0; k < 180; ++k) {
      const double x = -20 + 0.1 * i, a = 2 * M_PI * k / 180;
      const Eigen::Vector3f p(x, 6 * std::cos(a), 4 * std::sin(a));
      const bool target = std::abs(x - 10) < 3 && std::sin(a) > 0.9;
      map.all.points.push_back(p);
      map.all.colors.push_back(Color8(128, 128, 128));
      map.all.labels.push_back(target ? 1 : 0);
      if (target) {
        map.target.points.push_back(p);
        map.target.colors.push_back(kTumour);
        map.target.labels.push_back(1);
      }
    }
  }
  return map;
}

std::vector<ClassInfo> Classes() {
  return {{0, "background", Color8(0, 0, 0)}, {1, "tumour", kTumour}};
}

int CountColour(const cv::Mat& image, const cv::Rect& area, const cv::Vec3b& bgr) {
  int n = 0;
  for (int v = area.y; v < area.br().y; ++v) {
    for (int u = area.x; u < area.br().x; ++u) n += image.at<cv::Vec3b>(v, u) == bgr;
  }
  return n;
}

TEST(MapPicture, OpensTheTubeIntoTwoHalvesWithTheTargetInOne) {
  MapPictureOptions options;
  std::vector<Eigen::Vector3d> path;
  for (int i = 0; i <= 36; ++i) path.emplace_back(-18 + i, 0, 0);
  const cv::Mat image = RenderMapPicture(TubeMap(), path, Classes(), options, "tube");
  ASSERT_EQ(image.cols, options.width);
  ASSERT_EQ(image.rows, options.height);
  ASSERT_EQ(image.type(), CV_8UC3);

  // The panels as RenderMapPicture lays them out (inside their frames).
  const int panel_w = (options.width - 20 - 20) / 2;
  const cv::Rect left(11, 65, panel_w - 2, options.height - 64 - 56 - 2);
  const cv::Rect right(left.x + panel_w + 20, left.y, left.width, left.height);
  const cv::Vec3b tumour_bgr(kTumour[2], kTumour[1], kTumour[0]);
  const int tumour_left = CountColour(image, left, tumour_bgr);
  const int tumour_right = CountColour(image, right, tumour_bgr);
  // The patch lies in one half only (which one depends on the sign of the principal axes).
  EXPECT_GT(std::max(tumour_left, tumour_right), 500);
  EXPECT_EQ(std::min(tumour_left, tumour_right), 0);
  // Both halves show the gray wall, filling their panel from side to side (40 × 12 units into a
  // panel of aspect 770 : 480, so the width decides the scale), and the camera path over it.
  for (const cv::Rect& area : {left, right}) {
    EXPECT_GT(CountColour(image, area, cv::Vec3b(128, 128, 128)), 20000);
    EXPECT_GT(CountColour(image, area, cv::Vec3b(0, 0, 0)), 36 * 30);
    int u_min = area.br().x, u_max = area.x;
    for (int v = area.y; v < area.br().y; ++v) {
      for (int u = area.x; u < area.br().x; ++u) {
        if (image.at<cv::Vec3b>(v, u) != cv::Vec3b(128, 128, 128)) continue;
        u_min = std::min(u_min, u), u_max = std::max(u_max, u);
      }
    }
    EXPECT_LT(u_min - area.x, 12);  // an 8-px margin inside the frame
    EXPECT_LT(area.br().x - u_max, 12);
  }
  // The camera went along +x, so +x is to the right: the tumour patch (x in 7..13 of -20..20)
  // sits right of the middle.
  const cv::Rect& with_tumour = tumour_left > 0 ? left : right;
  double u_sum = 0;
  int n = 0;
  for (int v = with_tumour.y; v < with_tumour.br().y; ++v) {
    for (int u = with_tumour.x; u < with_tumour.br().x; ++u) {
      if (image.at<cv::Vec3b>(v, u) == tumour_bgr) u_sum += u, ++n;
    }
  }
  const double inner_x = with_tumour.x + 7, inner_w = with_tumour.width - 14;
  const double x_mean = -20 + 40 * (u_sum / n - inner_x) / inner_w;
  EXPECT_NEAR(x_mean, 10, 1.0);

  // The camera going the other way turns the picture round.
  std::reverse(path.begin(), path.end());
  const cv::Mat reversed = RenderMapPicture(TubeMap(), path, Classes(), options, "tube");
  u_sum = 0, n = 0;
  for (const cv::Rect& area : {left, right}) {
    for (int v = area.y; v < area.br().y; ++v) {
      for (int u = area.x; u < area.br().x; ++u) {
        if (reversed.at<cv::Vec3b>(v, u) == tumour_bgr) u_sum += u - area.x - 7, ++n;
      }
    }
  }
  ASSERT_GT(n, 0);
  EXPECT_NEAR(-20 + 40 * (u_sum / n) / (left.width - 14), -10, 1.0);
}

TEST(MapPicture, AnEmptyMapSaysSo) {
  const cv::Mat image = RenderMapPicture(SegmentedMap{}, {}, Classes(), {}, "empty");
  EXPECT_EQ(image.cols, MapPictureOptions{}.width);
  EXPECT_LT(CountColour(image, cv::Rect(0, 0, image.cols, image.rows), kWhite), image.total());
}

TEST(MapPicture, BadOptionsAreRefused) {
  MapPictureOptions options;
  options.width = 10;
  EXPECT_THROW(RenderMapPicture(TubeMap(), {}, Classes(), options, "x"), InputError);
}

TEST(SplatPoints, TheNearerPointWinsWhateverTheOrder) {
  const std::vector<Eigen::Vector3f> points = {{0, 0, 1}, {0, 0, -1}, {0, 0, 2}};
  const std::vector<cv::Vec3b> colours = {{1, 1, 1}, {2, 2, 2}, {3, 3, 3}};
  const cv::Rect area(0, 0, 21, 21);
  const OrthographicView view = FitView({{-1, -1, 0}, {1, 1, 0}}, Eigen::Vector3d::Zero(),
                                        Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), area);
  EXPECT_DOUBLE_EQ(view.px_per_unit, 10.5);
  const cv::Point2d centre = view.Project(Eigen::Vector3d::Zero());
  EXPECT_DOUBLE_EQ(centre.x, 10.5);
  EXPECT_DOUBLE_EQ(centre.y, 10.5);
  EXPECT_DOUBLE_EQ(view.Project(Eigen::Vector3d(1, 1, 0)).y, 0.0);  // up is up
  cv::Mat image(21, 21, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat depth(21, 21, CV_32F, cv::Scalar(std::numeric_limits<float>::infinity()));
  SplatPoints(view, points, colours, {}, 0, area, &image, &depth);
  EXPECT_EQ(image.at<cv::Vec3b>(10, 10), cv::Vec3b(2, 2, 2));  // z = -1 is nearest
  EXPECT_FLOAT_EQ(depth.at<float>(10, 10), -1.0f);
  // A selection leaves the others out; the clip rectangle holds the splats in.
  cv::Mat image2(21, 21, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat depth2(21, 21, CV_32F, cv::Scalar(std::numeric_limits<float>::infinity()));
  SplatPoints(view, points, colours, {true, false, true}, 3, cv::Rect(10, 10, 2, 2), &image2,
              &depth2);
  EXPECT_EQ(image2.at<cv::Vec3b>(10, 10), cv::Vec3b(1, 1, 1));
  EXPECT_EQ(image2.at<cv::Vec3b>(9, 9), kWhite);
  EXPECT_EQ(image2.at<cv::Vec3b>(12, 12), kWhite);
}

TEST(KeyframeSheet, ShowsTheFrameItsSegmentationAndItsDepth) {
  KeyframeTile tile;
  tile.frame_index = 12;
  tile.image = cv::Mat(64, 64, CV_8UC3, cv::Scalar(100, 100, 100));
  tile.labels = cv::Mat(64, 64, CV_8U, cv::Scalar(0));
  tile.labels(cv::Rect(16, 16, 32, 32)).setTo(1);
  tile.depth = cv::Mat(32, 32, CV_32F);  // another size: resampled to the tile
  for (int v = 0; v < 32; ++v) {
    for (int u = 0; u < 32; ++u) tile.depth.at<float>(v, u) = 5.0f + u;  // near left, far right
  }
  tile.depth(cv::Rect(0, 28, 4, 4)).setTo(0);  // no depth there
  const int px = 128;
  const cv::Mat sheet = RenderKeyframeSheet({tile, tile}, Classes(), "mm", "sheet", px);
  const int left = 70, top = 64, gap = 8;
  EXPECT_EQ(sheet.cols, left + 3 * (px + gap) + 90);
  EXPECT_EQ(sheet.rows, top + 2 * (px + gap) + 10);
  const int y = top + px + gap;                                                 // the second row
  EXPECT_EQ(sheet.at<cv::Vec3b>(y + 10, left + 10), cv::Vec3b(100, 100, 100));  // the frame
  // Segmentation: inside the class, half the image's gray and half the class colour (BGR).
  const cv::Vec3b inside = sheet.at<cv::Vec3b>(y + px / 2, left + px + gap + px / 2);
  EXPECT_EQ(inside,
            cv::Vec3b((100 + kTumour[2]) / 2, (100 + kTumour[1]) / 2, (100 + kTumour[0]) / 2));
  EXPECT_EQ(sheet.at<cv::Vec3b>(y + 5, left + px + gap + 5), cv::Vec3b(100, 100, 100));
  // Depth: the near side red, the far side blue, black where there is none.
  const int dx = left + 2 * (px + gap);
  const cv::Vec3b near = sheet.at<cv::Vec3b>(y + px / 2, dx + 2);
  const cv::Vec3b far = sheet.at<cv::Vec3b>(y + px / 2, dx + px - 3);
  EXPECT_GT(near[2], near[0] + 100) << near;
  EXPECT_GT(far[0], far[2]) << far;
  EXPECT_EQ(sheet.at<cv::Vec3b>(y + px - 2, dx + 2), cv::Vec3b(0, 0, 0));
}

TEST(KeyframeSheet, BadTilesAreRefusedAndNoneIsAPicture) {
  KeyframeTile gray;
  gray.image = cv::Mat(8, 8, CV_8U, cv::Scalar(0));
  EXPECT_THROW(RenderKeyframeSheet({gray}, Classes(), "mm", "x"), InputError);
  KeyframeTile bad_depth;
  bad_depth.image = cv::Mat(8, 8, CV_8UC3, cv::Scalar(0, 0, 0));
  bad_depth.depth = cv::Mat(8, 8, CV_16U, cv::Scalar(0));
  EXPECT_THROW(RenderKeyframeSheet({bad_depth}, Classes(), "mm", "x"), InputError);
  EXPECT_FALSE(RenderKeyframeSheet({}, Classes(), "mm", "none").empty());
}

}  // namespace
}  // namespace perseus::mapping

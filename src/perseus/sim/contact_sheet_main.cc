// perseus_sim_contact_sheet OUT.png [WIDTH HEIGHT] — renders frames of the CAO, BPH and
// submerged BPH phantoms with their depth (colour-mapped) and label maps side by side, for
// docs/sim_contact_sheet.png and for looking at the renderer while tuning it.
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "perseus/sim/renderer.h"

using namespace perseus;

namespace {

SE3 PoseOnPath(const sim::Phantom& ph, double s, double yaw_deg, double pitch_deg) {
  const sim::PathSample p = ph.PathAt(s);
  Eigen::Matrix3d R;
  R.col(2) = p.tangent;
  R.col(0) = p.lateral;
  R.col(1) = p.tangent.cross(p.lateral);
  const Eigen::Matrix3d turn = (Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(pitch_deg * M_PI / 180, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  return SE3(Mat3(R * turn), p.position);
}

cv::Mat ColourDepth(const cv::Mat& depth, double max_mm) {
  cv::Mat d8;
  depth.convertTo(d8, CV_8U, 255.0 / max_mm);
  cv::Mat c;
  cv::applyColorMap(255 - d8, c, cv::COLORMAP_TURBO);
  c.setTo(cv::Scalar(0, 0, 0), depth <= 0);
  return c;
}

cv::Mat ColourLabels(const cv::Mat& labels, const cv::Mat& depth) {
  static const cv::Vec3b kColours[] = {
      {90, 90, 90}, {60, 60, 230}, {230, 160, 40}, {60, 200, 60}, {200, 60, 200}};
  cv::Mat c(labels.size(), CV_8UC3, cv::Scalar(0, 0, 0));
  for (int y = 0; y < labels.rows; ++y) {
    for (int x = 0; x < labels.cols; ++x) {
      if (depth.at<float>(y, x) > 0) c.at<cv::Vec3b>(y, x) = kColours[labels.at<uint8_t>(y, x) % 5];
    }
  }
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s OUT.png [WIDTH HEIGHT] [difficulty] [FRAMES_DIR]\n", argv[0]);
    return 2;
  }
  const int w = argc > 3 ? std::stoi(argv[2]) : 400, h = argc > 3 ? std::stoi(argv[3]) : 300;
  const sim::Difficulty diff = sim::ParseDifficulty(argc > 4 ? argv[4] : "real");
  const FisheyeCamera cam = sim::MakeEndoscopeCamera(w, h);
  struct Shot {
    sim::PhantomKind kind;
    bool submerged;
    double s_frac, yaw, pitch;
  };
  // s_frac < 0: that many mm before the CAO tumour.
  const std::vector<Shot> shots = {
      {sim::PhantomKind::kCao, false, -16, 0, 0},  {sim::PhantomKind::kCao, false, -9, 12, -8},
      {sim::PhantomKind::kBph, false, 0.3, 0, 0},  {sim::PhantomKind::kBph, false, 0.62, 0, 5},
      {sim::PhantomKind::kBph, true, 0.62, -5, 0}, {sim::PhantomKind::kBph, true, 0.95, 35, 10}};
  std::vector<cv::Mat> rows;
  for (const Shot& shot : shots) {
    sim::PhantomOptions po;
    po.kind = shot.kind;
    po.seed = 3;
    const sim::Phantom ph = sim::MakePhantom(po);
    sim::RenderOptions ro = sim::RenderOptionsForDifficulty(diff);
    ro.submerged = shot.submerged;
    const sim::Renderer renderer(ph, cam, ro);
    const double s =
        shot.s_frac < 0
            ? ph.parameters.at("tumour_z_mm") - ph.path.front().position.z() + shot.s_frac
            : ph.explore_start_mm + shot.s_frac * (ph.explore_end_mm - ph.explore_start_mm);
    const sim::RenderedFrame f = renderer.Render(PoseOnPath(ph, s, shot.yaw, shot.pitch), 1, 0.0);
    if (argc > 5) {
      cv::imwrite(std::string(argv[5]) + "/frame" + std::to_string(rows.size()) + ".png", f.image);
    }
    cv::Mat row;
    cv::hconcat(
        std::vector<cv::Mat>{f.image, ColourDepth(f.depth, 40.0), ColourLabels(f.labels, f.depth)},
        row);
    const std::string title =
        sim::PhantomKindName(shot.kind) + (shot.submerged ? " submerged" : "");
    cv::putText(row, title, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {255, 255, 255}, 1,
                cv::LINE_AA);
    rows.push_back(row);
    std::printf("%s s=%.1f: %zu triangles\n", title.c_str(), s, ph.triangles.size());
  }
  cv::Mat sheet;
  cv::vconcat(rows, sheet);
  cv::imwrite(argv[1], sheet);
  return 0;
}

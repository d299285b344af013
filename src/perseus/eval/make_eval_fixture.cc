// Writes a small evaluation fixture for the CLI tests: DIR/ct_surface.ply, DIR/ct_target.ply,
// DIR/poses_gt.tum and two run folders DIR/exact and DIR/offset (0.5 mm outside the wall), each
// with map.ply, target.ply, registration.yaml (ct_from_slam, scale 40), trajectory.tum,
// timing.csv, plus DIR/corrupt.ply.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "perseus/geometry/sim3.h"
#include "perseus/io/point_cloud_io.h"
#include "perseus/io/trajectory_io.h"
#include "perseus/io/transform_io.h"
#include "perseus/util/file_util.h"
#include "perseus/util/random.h"

namespace {

using perseus::PointCloud;

PointCloud Tube(perseus::Rng& rng, int n, double offset, bool target_only = false) {
  PointCloud c;
  while (static_cast<int>(c.size()) < n) {
    const double a = rng.Uniform(0, 2 * M_PI), z = rng.Uniform(0, 40);
    if (target_only && a >= 1.0) continue;
    const double r =
        8.0 + 1.2 * std::sin(3 * a + 0.3 * z) + 0.8 * std::cos(a - 0.5) * std::sin(z / 4) + offset;
    c.points.emplace_back(r * std::cos(a) + 0.01 * z * z, r * std::sin(a), z);
  }
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  std::filesystem::create_directories(dir);
  perseus::Rng rng(3);
  perseus::WritePly(dir + "/ct_surface.ply", Tube(rng, 60000, 0.0));
  perseus::WritePly(dir + "/ct_target.ply", Tube(rng, 10000, 0.0, true));
  const perseus::Sim3 ct_from_slam(
      40.0, Eigen::Quaterniond(Eigen::AngleAxisd(0.4, perseus::Vec3(0, 1, 1).normalized())),
      perseus::Vec3(5, 6, 7));
  perseus::Trajectory gt, est;
  for (int i = 0; i < 30; ++i) {
    const perseus::SE3 pose(Eigen::Quaterniond::Identity(), perseus::Vec3(0, 0.1 * i, 1.0 * i));
    gt.Append(i * 40'000'000LL, pose);
    est.Append(i * 40'000'000LL, ct_from_slam.Inverse().TransformPose(pose));
  }
  perseus::WriteTum(dir + "/poses_gt.tum", gt);
  for (const auto& [name, offset] :
       {std::pair<std::string, double>{"exact", 0.0}, {"offset", 0.5}}) {
    const std::string run = dir + "/" + name;
    std::filesystem::create_directories(run);
    PointCloud map = Tube(rng, 15000, offset), target = Tube(rng, 3000, offset, true);
    for (auto* c : {&map, &target})
      for (auto& p : c->points) p = (ct_from_slam.Inverse() * p.cast<double>()).cast<float>();
    perseus::WritePly(run + "/map.ply", map);
    perseus::WritePly(run + "/target.ply", target);
    perseus::WriteTransformYaml(run + "/registration.yaml", "ct_from_slam", ct_from_slam.Matrix());
    perseus::WriteTum(run + "/trajectory.tum", est);
    perseus::WriteTextFileAtomically(
        run + "/timing.csv",
        "frame,t_ns,phase,ms\n0,0,track,20\n1,1,track,30\n-1,0,global_ba,100\n");
  }
  perseus::WriteTextFileAtomically(dir + "/corrupt.ply", "ply\nformat binary_little_endian 1.0\n");
  return 0;
}

#include "perseus/pipeline/live_view.h"

#include <filesystem>
#include <fstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus::pipeline {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A 16 × 12 grid over a 64 × 48 image (stride 4), looking at a wall 10 mm away, with a cell of
// the far lumen at 40 mm (beyond 2.5 × the median) and the image's left column masked out.
slam::KeyframeResult Wall(const slam::GridCamera& grid) {
  slam::KeyframeResult kf;
  kf.frame_index = 7;
  kf.world_from_cam = SE3(Eigen::Quaterniond::Identity(), Vec3(0, 0, 5));
  kf.inv_depth = cv::Mat(grid.height, grid.width, CV_32F, cv::Scalar(0.1f));
  kf.inv_depth.at<float>(6, 8) = 1.0f / 40;
  kf.image = cv::Mat(48, 64, CV_8UC3, cv::Scalar(30, 60, 90));  // BGR
  kf.valid = cv::Mat(48, 64, CV_8U, cv::Scalar(255));
  kf.valid.colRange(0, 4).setTo(0);
  return kf;
}

TEST(LiveView, LayersPlaceEachCellWithItsKeyframesPose) {
  const slam::GridCamera grid = slam::GridCamera::FromInput(64, 48, 50, 50, 31.5, 23.5, 4);
  cv::Mat labels(48, 64, CV_8U, cv::Scalar(0));
  labels(cv::Rect(32, 0, 32, 48)).setTo(1);  // the right half is the tumour
  const std::vector<mapping::ClassInfo> classes = {{0, "background", Color8(0, 0, 0)},
                                                   {1, "tumour", Color8(255, 60, 60)}};
  const auto layers = LiveMapLayers({Wall(grid)}, grid, {{7, labels}}, classes);
  ASSERT_EQ(layers.size(), 2u);
  // 16 × 12 cells, less the masked column and the far cell; half of them the tumour's.
  EXPECT_EQ(layers[0].points.size() + layers[1].points.size(), 16u * 12 - 12 - 1);
  EXPECT_EQ(layers[1].name, "tumour");
  EXPECT_EQ(layers[1].points.size(), 8u * 12 - 1);
  for (const auto& layer : layers) {
    for (const Eigen::Vector3f& p : layer.points) EXPECT_NEAR(p.z(), 15.0, 1e-4);  // 5 + 10 mm
  }
  EXPECT_EQ(layers[0].colors[0], Color8(90, 60, 30));  // the image's colour, RGB
  EXPECT_EQ(layers[1].colors[0], Color8(255, 60, 60));
  // Without labels every cell is tissue.
  const auto unlabelled = LiveMapLayers({Wall(grid)}, grid, {}, classes);
  EXPECT_EQ(unlabelled[0].points.size(), 16u * 12 - 12 - 1);
}

mapping::MapViewerOptions FakeThreeJs() {
  const std::string dir = testing::TempDir() + "/three";
  fs::create_directories(dir + "/examples/js/controls");
  std::ofstream(dir + "/three.min.js") << "/* three.js stand-in */\n";
  std::ofstream(dir + "/examples/js/controls/OrbitControls.js") << "/* controls stand-in */\n";
  mapping::MapViewerOptions options;
  options.three_js_dir = dir;
  return options;
}

TEST(LiveView, ServesThePageAndEachNewMapOnce) {
  LiveViewServer server(0, "live <run>", FakeThreeJs());
  ASSERT_GT(server.port(), 0);
  EXPECT_EQ(server.url(), "http://127.0.0.1:" + std::to_string(server.port()) + "/");
  httplib::Client client("127.0.0.1", server.port());
  const auto page = client.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_THAT(page->body, HasSubstr("const PERSEUS_MAP = {\"live\":\"/map.json\"};"));
  EXPECT_THAT(page->body, HasSubstr("<title>live &lt;run&gt;</title>"));

  auto get = [&](const std::string& path) {
    const auto res = client.Get(path.c_str());
    EXPECT_TRUE(res);
    return res ? nlohmann::json::parse(res->body) : nlohmann::json();
  };
  nlohmann::json reply = get("/map.json");
  EXPECT_EQ(reply["version"], 0);
  EXPECT_FALSE(reply.contains("map"));

  server.Publish(R"({"layers":[],"paths":[]})", "frame 10 of 90, 2 keyframes");
  reply = get("/map.json?seen=0");
  EXPECT_EQ(reply["version"], 1);
  EXPECT_EQ(reply["status"], "frame 10 of 90, 2 keyframes");
  ASSERT_TRUE(reply.contains("map"));
  EXPECT_TRUE(reply["map"]["layers"].empty());
  // A page that has seen version 1 gets the status alone.
  server.SetStatus("global BA");
  reply = get("/map.json?seen=1");
  EXPECT_EQ(reply["status"], "global BA");
  EXPECT_FALSE(reply.contains("map"));
  EXPECT_EQ(server.version(), 1);
  // The last map reaches the page before the server goes: Linger waits for its fetch.
  server.Publish(R"({"layers":[],"paths":[]})", "done");
  std::thread browser([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    httplib::Client other("127.0.0.1", server.port());
    EXPECT_TRUE(other.Get("/map.json?seen=1"));
  });
  server.Linger(30.0);
  browser.join();
  reply = get("/map.json?seen=2");
  EXPECT_EQ(reply["status"], "done");

  // A second server cannot take the same port: a one-line error naming it.
  try {
    LiveViewServer again(server.port(), "t", FakeThreeJs());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(fmt::format("cannot listen on 127.0.0.1:{}", server.port())));
  }
}

TEST(LiveView, MissingThreeJsIsAnErrorBeforeListening) {
  mapping::MapViewerOptions options;
  options.three_js_dir = testing::TempDir() + "/nowhere";
  EXPECT_THROW(LiveViewServer(0, "t", options), InputError);
  EXPECT_THROW(LiveViewServer(70000, "t", FakeThreeJs()), InputError);
}

}  // namespace
}  // namespace perseus::pipeline

#include "perseus/mapping/map_viewer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"
#include "perseus/util/testing.h"

namespace perseus::mapping {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string Base64Text(const std::string& bytes) {
  return Base64Encode(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
}

TEST(MapViewer, Base64MatchesRfc4648) {
  EXPECT_EQ(Base64Text(""), "");
  EXPECT_EQ(Base64Text("f"), "Zg==");
  EXPECT_EQ(Base64Text("fo"), "Zm8=");
  EXPECT_EQ(Base64Text("foo"), "Zm9v");
  EXPECT_EQ(Base64Text("foob"), "Zm9vYg==");
  EXPECT_EQ(Base64Text("fooba"), "Zm9vYmE=");
  EXPECT_EQ(Base64Text("foobar"), "Zm9vYmFy");
  EXPECT_EQ(Base64Text(std::string("\xff\xfe\x00", 3)), "//4A");
}

// The inverse of Base64Encode, for reading the page back.
std::vector<uint8_t> Base64Decode(const std::string& text) {
  static const std::string kAlphabet =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<uint8_t> out;
  uint32_t bits = 0;
  int count = 0;
  for (char c : text) {
    if (c == '=') break;
    const size_t v = kAlphabet.find(c);
    EXPECT_NE(v, std::string::npos) << "not base64: " << c;
    bits = (bits << 6) | static_cast<uint32_t>(v);
    count += 6;
    if (count >= 8) {
      count -= 8;
      out.push_back(static_cast<uint8_t>((bits >> count) & 0xff));
    }
  }
  return out;
}

ViewerLayer Layer(const std::string& name, int n, bool keep_dense) {
  ViewerLayer layer;
  layer.name = name;
  layer.keep_dense = keep_dense;
  for (int i = 0; i < n; ++i) {
    layer.points.emplace_back(0.1f * i, std::sin(0.01f * i), 2.0f);
    layer.colors.push_back(Color8(static_cast<uint8_t>(i % 256), 10, 20));
  }
  return layer;
}

TEST(MapViewer, ThinsTheTissueBeforeTheTargets) {
  const std::vector<ViewerLayer> layers = {Layer("tissue", 10000, false),
                                           Layer("tumour", 1500, true)};
  // Everything fits.
  auto selected = SelectViewerPoints(layers, 20000);
  EXPECT_EQ(selected[0].size(), 10000u);
  EXPECT_EQ(selected[1].size(), 1500u);
  // The tissue gives way: every 4th of its points fills the 2500 left beside the whole target.
  selected = SelectViewerPoints(layers, 4000);
  EXPECT_EQ(selected[1].size(), 1500u);
  EXPECT_EQ(selected[0].size(), 2500u);
  EXPECT_EQ(selected[0][1], 4u);
  // No room beside the target: the tissue goes, and the target is thinned.
  selected = SelectViewerPoints(layers, 1000);
  EXPECT_TRUE(selected[0].empty());
  EXPECT_EQ(selected[1].size(), 750u);
  for (int budget : {1000, 1499, 1500, 1501, 3333, 11499, 11500}) {
    selected = SelectViewerPoints(layers, budget);
    EXPECT_LE(selected[0].size() + selected[1].size(), static_cast<size_t>(budget)) << budget;
    EXPECT_TRUE(std::is_sorted(selected[0].begin(), selected[0].end()));
  }
}

TEST(MapViewer, SegmentedMapLayersSplitTheTissueFromEachClass) {
  SegmentedMap map;
  const std::array<uint8_t, 5> labels = {0, 1, 2, 0, 7};
  for (size_t i = 0; i < labels.size(); ++i) {
    map.all.points.emplace_back(static_cast<float>(i), 0, 0);
    map.all.colors.push_back(Color8(50, 60, 70));
    map.all.labels.push_back(labels[i]);
  }
  const std::vector<ClassInfo> classes = {{0, "background", Color8(0, 0, 0)},
                                          {1, "median lobe", Color8(0, 200, 0)},
                                          {2, "left lobe", Color8(0, 0, 255)}};
  const std::vector<ViewerLayer> layers = SegmentedMapLayers(map, classes);
  ASSERT_EQ(layers.size(), 4u);
  EXPECT_EQ(layers[0].name, "tissue");
  EXPECT_FALSE(layers[0].keep_dense);
  ASSERT_EQ(layers[0].points.size(), 2u);
  EXPECT_EQ(layers[0].points[1].x(), 3.0f);
  EXPECT_EQ(layers[0].colors[0], Color8(50, 60, 70));  // the image's colour
  EXPECT_EQ(layers[1].name, "median lobe");
  EXPECT_TRUE(layers[1].keep_dense);
  ASSERT_EQ(layers[1].points.size(), 1u);
  EXPECT_EQ(layers[1].colors[0], Color8(0, 200, 0));  // the class's colour
  EXPECT_EQ(layers[2].name, "left lobe");
  EXPECT_EQ(layers[3].name, "label 7");  // a label the run has no class for
  EXPECT_EQ(layers[3].colors[0], Color8(255, 0, 0));
}

TEST(MapViewer, CloudLayerKeepsTheCloudsColoursOrGivesItOne) {
  PointCloud cloud;
  cloud.points = {{0, 0, 0}, {1, 0, 0}};
  ViewerLayer layer = CloudLayer("ct", cloud, Color8(120, 160, 200));
  ASSERT_EQ(layer.colors.size(), 2u);
  EXPECT_EQ(layer.colors[1], Color8(120, 160, 200));
  EXPECT_EQ(layer.swatch, Color8(120, 160, 200));
  cloud.colors = {Color8(10, 20, 30), Color8(30, 40, 50)};
  layer = CloudLayer("map", cloud, Color8(120, 160, 200));
  EXPECT_EQ(layer.colors[0], Color8(10, 20, 30));
  EXPECT_EQ(layer.swatch, Color8(20, 30, 40));  // the mean, for the legend
  EXPECT_EQ(layer.name, "map");
}

// A stand-in for Debian's three.js: the page only copies the files.
std::string FakeThreeJs(const std::string& dir) {
  fs::create_directories(dir + "/examples/js/controls");
  std::ofstream(dir + "/three.min.js") << "/* three.js stand-in */ var THREE = {};\n";
  std::ofstream(dir + "/examples/js/controls/OrbitControls.js") << "/* controls stand-in */\n";
  return dir;
}

// The data block of a page.
nlohmann::json PageData(const std::string& html) {
  const std::string start = "const PERSEUS_MAP = ";
  const size_t a = html.find(start);
  EXPECT_NE(a, std::string::npos);
  const size_t b = html.find(";\n</script>", a);
  EXPECT_NE(b, std::string::npos);
  return nlohmann::json::parse(html.substr(a + start.size(), b - a - start.size()));
}

TEST(MapViewer, PageHoldsTheLibraryAndThePointsToTheirQuantisation) {
  MapViewerOptions options;
  options.three_js_dir = FakeThreeJs(testing::TempDir() + "/three");
  ViewerLayer tissue = Layer("tissue", 3000, false);
  ViewerLayer tumour = Layer("tumour </script> & co", 400, true);
  for (auto& p : tumour.points) p.z() = -5.0f;
  const ViewerPath path{"camera path", {{-1, 0, 0}, {0, 0.5, 0}, {310, 1, 4}}, Color8(0, 255, 16)};
  const std::string html = MapViewerHtml({tissue, tumour}, {path}, "cao <demo> & \"run\"", options);

  EXPECT_THAT(html, HasSubstr("/* three.js stand-in */"));
  EXPECT_THAT(html, HasSubstr("/* controls stand-in */"));
  EXPECT_THAT(html, HasSubstr("<title>cao &lt;demo&gt; &amp; &quot;run&quot;</title>"));
  // A name that holds "</script>" does not end the data block: only the page's four scripts end.
  size_t ends = 0;
  for (size_t at = html.find("</script"); at != std::string::npos;
       at = html.find("</script", at + 1)) {
    ++ends;
  }
  EXPECT_EQ(ends, 4u);

  const nlohmann::json data = PageData(html);
  EXPECT_EQ(data["unit"], "mm");
  ASSERT_EQ(data["paths"].size(), 1u);
  EXPECT_EQ(data["paths"][0]["name"], "camera path");
  EXPECT_EQ(data["paths"][0]["color"], "#00ff10");
  ASSERT_EQ(data["paths"][0]["points"].size(), 3u);
  EXPECT_EQ(data["paths"][0]["points"][2][0].get<double>(), 310.0);
  ASSERT_EQ(data["layers"].size(), 2u);
  EXPECT_EQ(data["layers"][1]["name"], "tumour </script> & co");
  const Eigen::Vector3d lo(data["lo"][0].get<double>(), data["lo"][1].get<double>(),
                           data["lo"][2].get<double>());
  const Eigen::Vector3d step(data["step"][0].get<double>(), data["step"][1].get<double>(),
                             data["step"][2].get<double>());
  // The bounds take in the camera path: x from −1 to 310.
  EXPECT_NEAR(lo.x(), -1.0, 1e-9);
  EXPECT_NEAR(step.x(), 311.0 / 65535, 1e-9);
  EXPECT_GT(data["point_size"].get<double>(), 0.0);
  for (size_t l = 0; l < 2; ++l) {
    const ViewerLayer& layer = l == 0 ? tissue : tumour;
    const nlohmann::json& page_layer = data["layers"][l];
    ASSERT_EQ(page_layer["count"].get<size_t>(), layer.points.size());
    EXPECT_EQ(page_layer["total"].get<size_t>(), layer.points.size());
    const std::vector<uint8_t> q = Base64Decode(page_layer["positions"].get<std::string>());
    const std::vector<uint8_t> rgb = Base64Decode(page_layer["colors"].get<std::string>());
    ASSERT_EQ(q.size(), 6 * layer.points.size());
    ASSERT_EQ(rgb.size(), 3 * layer.points.size());
    double worst = 0;
    for (size_t i = 0; i < layer.points.size(); ++i) {
      for (int a = 0; a < 3; ++a) {
        const int v = q[6 * i + 2 * a] | (q[6 * i + 2 * a + 1] << 8);  // little-endian
        const double x = lo[a] + step[a] * v;
        worst = std::max(worst, std::abs(x - layer.points[i][a]) / step[a]);
        ASSERT_EQ(rgb[3 * i + a], layer.colors[i][a]);
      }
    }
    EXPECT_LE(worst, 0.5 + 1e-3) << "in steps, layer " << l;  // float points, rounded
  }
}

TEST(MapViewer, ThinnedPageSaysHowManyItHolds) {
  MapViewerOptions options;
  options.three_js_dir = FakeThreeJs(testing::TempDir() + "/three");
  options.max_points = 1000;
  const nlohmann::json data = PageData(
      MapViewerHtml({Layer("tissue", 5000, false), Layer("tumour", 200, true)}, {}, "t", options));
  EXPECT_EQ(data["layers"][0]["count"], 715);  // every 7th: 800 would need 6.25
  EXPECT_EQ(data["layers"][0]["total"], 5000);
  EXPECT_EQ(data["layers"][1]["count"], 200);
  EXPECT_TRUE(data["paths"].empty());
}

TEST(MapViewer, FirstViewLooksAtTheVisibleLayers) {
  MapViewerOptions options;
  options.three_js_dir = FakeThreeJs(testing::TempDir() + "/three");
  ViewerLayer ct = Layer("CT", 2000, false);
  for (auto& p : ct.points) p += Eigen::Vector3f(1000, 0, 0);
  ct.visible = false;
  const nlohmann::json data =
      PageData(MapViewerHtml({Layer("map", 2000, false), ct}, {}, "t", options));
  EXPECT_EQ(data["layers"][1]["visible"], false);
  // The map runs from x = 0 to 200 (its mean near 100); the hidden CT, 1000 mm away, is left out.
  EXPECT_NEAR(data["view"]["centre"][0].get<double>(), 100.0, 1.0);
  EXPECT_NEAR(data["view"]["radius"].get<double>(), 100.0, 1.0);
}

TEST(MapViewer, EmptyMapStillMakesAPage) {
  MapViewerOptions options;
  options.three_js_dir = FakeThreeJs(testing::TempDir() + "/three");
  const nlohmann::json data =
      PageData(MapViewerHtml({Layer("tissue", 0, false)}, {}, "t", options));
  EXPECT_EQ(data["layers"][0]["count"], 0);
  EXPECT_GT(data["view"]["radius"].get<double>(), 0.0);
}

TEST(MapViewer, MissingThreeJsNamesTheFileAndThePackage) {
  MapViewerOptions options;
  options.three_js_dir = testing::TempDir() + "/nowhere";
  try {
    MapViewerHtml({Layer("tissue", 10, false)}, {}, "t", options);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("nowhere/three.min.js"));
    EXPECT_THAT(e.what(), HasSubstr("libjs-three"));
  }
  options.max_points = 10;
  EXPECT_THROW(MapViewerHtml({}, {}, "t", options), InputError);
}

TEST(MapViewer, WritesThePageAtomically) {
  MapViewerOptions options;
  options.three_js_dir = FakeThreeJs(testing::TempDir() + "/three");
  const std::string path = testing::TempDir() + "/map.html";
  WriteMapViewer(path, {Layer("tissue", 10, false)}, {}, "t", options);
  EXPECT_THAT(ReadTextFile(path), HasSubstr("const PERSEUS_MAP = "));
  // A failure leaves the old page in place.
  options.three_js_dir = testing::TempDir() + "/nowhere";
  EXPECT_THROW(WriteMapViewer(path, {Layer("tissue", 10, false)}, {}, "t", options), InputError);
  EXPECT_THAT(ReadTextFile(path), HasSubstr("const PERSEUS_MAP = "));
}

}  // namespace
}  // namespace perseus::mapping

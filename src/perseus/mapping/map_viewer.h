// A 3D view of a point cloud in the browser: one self-contained HTML file (`perseus run` writes
// map.html) that opens from disk, offline, in any browser with WebGL. The user turns the map,
// hides and shows its layers (the tissue and each target class) and its paths (the keyframes'
// camera path; with a robot, where the robot held the camera), and measures: shift+click on two
// points gives their distance in the map's unit.
//
// The page carries its own copy of three.js (Debian's libjs-three: three.min.js and its
// OrbitControls), so it needs nothing beside it. The points are stored in it as 16-bit
// coordinates over the cloud's bounding box (a step of at most 1/65535 of its longest side: 1.2
// µm on an 80-mm airway) and 8-bit colours, base64-encoded; a cloud larger than the page's budget
// is thinned evenly, the target layers last.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "perseus/io/point_cloud_io.h"
#include "perseus/mapping/segmented_map.h"

namespace perseus::mapping {

// One layer of the view, with a checkbox of its own.
struct ViewerLayer {
  std::string name;
  std::vector<Eigen::Vector3f> points;
  std::vector<Color8> colors;  // RGB, one per point
  // Thinned only after every layer without it (the target classes: all of a tumour's points
  // stay as long as they fit into the budget).
  bool keep_dense = false;
  Color8 swatch = Color8(170, 170, 170);  // its colour in the legend
  bool visible = true;                    // shown when the page opens
};

// A polyline drawn over the points (a camera path), with a checkbox of its own.
struct ViewerPath {
  std::string name;
  std::vector<Eigen::Vector3d> points;  // in order, in the layers' frame
  Color8 color = Color8(255, 212, 0);
};

struct MapViewerOptions {
  // Where three.min.js and examples/js/controls/OrbitControls.js are (Debian's libjs-three).
  std::string three_js_dir = "/usr/share/javascript/three";
  // The most points the page holds (over all layers); ≥ 1000.
  int max_points = 400000;
  // Unit of the coordinates, for the measurement ("mm" for a metric or registered map).
  std::string unit = "mm";
  bool Check() const;
};

// The layers of a segmented map: "tissue" (the points of label 0 in the image's colours), then
// one layer per target class in its class colour (a label without a class: red, named by its
// value).
std::vector<ViewerLayer> SegmentedMapLayers(const SegmentedMap& map,
                                            const std::vector<ClassInfo>& classes);

// A point cloud as one layer, in its own colours (or `color` for a cloud without colours).
ViewerLayer CloudLayer(const std::string& name, const PointCloud& cloud, const Color8& color);

// Which points of each layer the page keeps (indices, in order), with at most max_points in all:
// the layers without keep_dense are thinned first (every k-th point), then, if need be, the
// others.
std::vector<std::vector<size_t>> SelectViewerPoints(const std::vector<ViewerLayer>& layers,
                                                    int max_points);

// The page's data: a JSON object with the points of each layer (encoded as above), the paths and
// the first view. `"live": URL` in place of it makes a live page, which asks URL once a second
// for {"version": N, "status": TEXT, "map": DATA} and shows each new version's map (the map may
// be left out when the version is the one the page asked with, `?seen=N`; pipeline/live_view.h).
std::string MapViewerData(const std::vector<ViewerLayer>& layers,
                          const std::vector<ViewerPath>& paths, const MapViewerOptions& options);

// The page around `data` (MapViewerData's, or a live page's {"live": URL}). Throws InputError
// naming the file when a three.js file is missing or unreadable.
std::string MapViewerPage(const std::string& data, const std::string& title,
                          const MapViewerOptions& options);

// MapViewerPage(MapViewerData(...)). Each path with two or more points is drawn as a line with a
// dot where it starts.
std::string MapViewerHtml(const std::vector<ViewerLayer>& layers,
                          const std::vector<ViewerPath>& paths, const std::string& title,
                          const MapViewerOptions& options);

// Writes MapViewerHtml(...) to `path` atomically.
void WriteMapViewer(const std::string& path, const std::vector<ViewerLayer>& layers,
                    const std::vector<ViewerPath>& paths, const std::string& title,
                    const MapViewerOptions& options);

// Standard base64 (RFC 4648, with '=' padding) of `size` bytes.
std::string Base64Encode(const uint8_t* data, size_t size);

}  // namespace perseus::mapping

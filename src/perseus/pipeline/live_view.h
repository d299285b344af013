// The live view (DESIGN §11): while `perseus run --live-view PORT` streams, a browser at
// http://127.0.0.1:PORT/ shows the map as SLAM builds it: every keyframe's depth grid placed with
// its current pose (the bundle adjustment moves both), in the image's colours, the target classes
// in theirs (each keyframe segmented once, when it first appears; the run's map reuses those
// labels), and the keyframes' camera path. The page (mapping/map_viewer.h, in its live form) asks
// once a second and redraws when the map has changed; the user's view is kept.
//
// It listens on 127.0.0.1 only: the images are a patient's (from another machine, reach it
// through `ssh -L PORT:127.0.0.1:PORT`). The server ends with the run; map.html in the run folder
// then holds the final, filtered and registered map.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "perseus/mapping/map_viewer.h"
#include "perseus/mapping/segmented_map.h"
#include "perseus/slam/slam.h"

namespace perseus::pipeline {

class LiveViewServer {
 public:
  // Serves the live page on 127.0.0.1:`port` (0: any free port; port() says which). Throws
  // InputError when three.js is missing or the port cannot be bound, naming the port.
  LiveViewServer(int port, const std::string& title, const mapping::MapViewerOptions& viewer);
  ~LiveViewServer();  // stops serving
  LiveViewServer(const LiveViewServer&) = delete;
  LiveViewServer& operator=(const LiveViewServer&) = delete;

  int port() const;
  std::string url() const;
  // A new map (MapViewerData's JSON text) and a status line; the page redraws.
  void Publish(std::string map_json, std::string status);
  // A new status line only (the work after the stream: the global BA, the map).
  void SetStatus(std::string status);
  // How many maps were published.
  int version() const;
  // Waits up to `seconds` for a page to fetch the latest map, when a page has been seen at all
  // (so that the final map reaches it before the run ends and the server with it).
  void Linger(double seconds);

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

// The live map's layers: each keyframe's grid cells with an inverse depth above
// `min_inverse_depth` and a depth within `max_depth_over_median` of the keyframe's median,
// back-projected through `grid` with the keyframe's pose, coloured by the image at the cell's
// centre; the cells whose label (labels_by_frame[frame_index], at the image's size, when there)
// is a target class go to that class's layer (mapping::SegmentedMapLayers' layout).
std::vector<mapping::ViewerLayer> LiveMapLayers(const std::vector<slam::KeyframeResult>& keyframes,
                                                const slam::GridCamera& grid,
                                                const std::map<int, cv::Mat>& labels_by_frame,
                                                const std::vector<mapping::ClassInfo>& classes,
                                                double min_inverse_depth = 1e-3,
                                                double max_depth_over_median = 2.5);

}  // namespace perseus::pipeline

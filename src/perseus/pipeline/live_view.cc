#include "perseus/pipeline/live_view.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <mutex>
#include <thread>

#include <sys/socket.h>

#include <fmt/format.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "perseus/util/check.h"
#include "perseus/util/statistics.h"

namespace perseus::pipeline {

class LiveViewServer::Impl {
 public:
  httplib::Server server;
  std::thread thread;
  int port = 0;
  std::string page;

  mutable std::mutex mutex;
  std::condition_variable sent;
  std::string map_json, status;
  int version = 0;
  int sent_version = -1;  // the latest version a page was sent; -1: no page yet

  // {"version": N, "status": TEXT[, "map": DATA]}: the map only when the page has not seen it.
  std::string Reply(int seen) {
    std::lock_guard<std::mutex> lock(mutex);
    std::string reply =
        fmt::format(R"({{"version":{},"status":{})", version, nlohmann::json(status).dump());
    if (seen != version && !map_json.empty()) reply += ",\"map\":" + map_json;
    sent_version = version;
    sent.notify_all();
    return reply + "}";
  }
};

LiveViewServer::LiveViewServer(int port, const std::string& title,
                               const mapping::MapViewerOptions& viewer)
    : impl_(std::make_unique<Impl>()) {
  PERSEUS_CHECK(port >= 0 && port <= 65535, "live view: port {} is not in 0..65535", port);
  impl_->page = mapping::MapViewerPage(R"({"live":"/map.json"})", title, viewer);
  Impl* impl = impl_.get();
  impl->server.Get("/", [impl](const httplib::Request&, httplib::Response& res) {
    res.set_content(impl->page, "text/html; charset=utf-8");
  });
  impl->server.Get("/map.json", [impl](const httplib::Request& req, httplib::Response& res) {
    const int seen = req.has_param("seen") ? std::atoi(req.get_param_value("seen").c_str()) : -1;
    res.set_header("Cache-Control", "no-store");
    res.set_content(impl->Reply(seen), "application/json");
  });
  // SO_REUSEADDR only: httplib's default adds SO_REUSEPORT, with which a second run on the same
  // port would share it with the first instead of failing.
  impl->server.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });
  if (port == 0) {
    impl->port = impl->server.bind_to_any_port("127.0.0.1");
  } else {
    impl->port = impl->server.bind_to_port("127.0.0.1", port) ? port : -1;
  }
  PERSEUS_CHECK(impl->port > 0, "live view: cannot listen on 127.0.0.1:{} (is it in use?)", port);
  impl->thread = std::thread([impl] { impl->server.listen_after_bind(); });
}

LiveViewServer::~LiveViewServer() {
  impl_->server.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

int LiveViewServer::port() const { return impl_->port; }

std::string LiveViewServer::url() const { return fmt::format("http://127.0.0.1:{}/", port()); }

void LiveViewServer::Publish(std::string map_json, std::string status) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->map_json = std::move(map_json);
  impl_->status = std::move(status);
  ++impl_->version;
}

void LiveViewServer::SetStatus(std::string status) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->status = std::move(status);
}

void LiveViewServer::Linger(double seconds) {
  std::unique_lock<std::mutex> lock(impl_->mutex);
  if (impl_->sent_version < 0) return;
  impl_->sent.wait_for(lock, std::chrono::duration<double>(seconds),
                       [&] { return impl_->sent_version == impl_->version; });
}

int LiveViewServer::version() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->version;
}

std::vector<mapping::ViewerLayer> LiveMapLayers(const std::vector<slam::KeyframeResult>& keyframes,
                                                const slam::GridCamera& grid,
                                                const std::map<int, cv::Mat>& labels_by_frame,
                                                const std::vector<mapping::ClassInfo>& classes,
                                                double min_inverse_depth,
                                                double max_depth_over_median) {
  mapping::SegmentedMap map;
  PointCloud& cloud = map.all;
  const size_t cells = keyframes.size() * static_cast<size_t>(grid.size());
  cloud.points.reserve(cells);
  cloud.colors.reserve(cells);
  cloud.labels.reserve(cells);
  for (const slam::KeyframeResult& kf : keyframes) {
    PERSEUS_REQUIRE(kf.inv_depth.type() == CV_32F && kf.inv_depth.rows == grid.height &&
                    kf.inv_depth.cols == grid.width);
    std::vector<float> depths;
    for (int p = 0; p < grid.size(); ++p) {
      const float x = kf.inv_depth.at<float>(p);
      if (x > min_inverse_depth) depths.push_back(1.0f / x);
    }
    if (depths.empty()) continue;
    const double far = max_depth_over_median * Median(std::move(depths));
    const auto found = labels_by_frame.find(kf.frame_index);
    const cv::Mat* labels = found == labels_by_frame.end() ? nullptr : &found->second;
    const double sx = static_cast<double>(kf.image.cols) / grid.width;
    const double sy = static_cast<double>(kf.image.rows) / grid.height;
    for (int v = 0; v < grid.height; ++v) {
      for (int u = 0; u < grid.width; ++u) {
        const float x = kf.inv_depth.at<float>(v, u);
        if (x <= min_inverse_depth || 1.0 / x > far) continue;
        // The cell's centre in the image (GridCamera::FromInput's pixel centres).
        const int iu = std::clamp(static_cast<int>((u + 0.5) * sx), 0, kf.image.cols - 1);
        const int iv = std::clamp(static_cast<int>((v + 0.5) * sy), 0, kf.image.rows - 1);
        if (!kf.valid.empty() && kf.valid.at<uint8_t>(iv, iu) == 0) continue;
        const Vec3 ray((u - grid.cx) / grid.fx, (v - grid.cy) / grid.fy, 1.0);
        cloud.points.push_back((kf.world_from_cam * (ray / x)).cast<float>());
        const cv::Vec3b bgr = kf.image.at<cv::Vec3b>(iv, iu);
        cloud.colors.push_back(Color8(bgr[2], bgr[1], bgr[0]));
        uint8_t label = 0;
        if (labels && !labels->empty()) {
          const int lu = std::clamp(iu * labels->cols / kf.image.cols, 0, labels->cols - 1);
          const int lv = std::clamp(iv * labels->rows / kf.image.rows, 0, labels->rows - 1);
          label = labels->at<uint8_t>(lv, lu);
        }
        cloud.labels.push_back(label);
      }
    }
  }
  return mapping::SegmentedMapLayers(map, classes);
}

}  // namespace perseus::pipeline

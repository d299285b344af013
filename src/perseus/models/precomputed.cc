#include "perseus/models/precomputed.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <filesystem>
#include <numeric>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "perseus/util/check.h"
#include "perseus/util/file_util.h"

namespace perseus::models {
namespace {

namespace fs = std::filesystem;

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

class PrecomputedSegmenter : public Segmenter {
 public:
  explicit PrecomputedSegmenter(const ModelCard& card) : Segmenter(card), index_(card, {".png"}) {}

  Segmentation Segment(const cv::Mat& bgr, const FrameRef& frame) override {
    const std::string& path = index_.Find(frame);
    const cv::Mat mask = cv::imread(path, cv::IMREAD_UNCHANGED);
    PERSEUS_CHECK(!mask.empty(), "{}: cannot read the mask (corrupt PNG?)", path);
    PERSEUS_CHECK(mask.type() == CV_8UC1,
                  "{}: expected an 8-bit single-channel label PNG, found {} channels of depth {}",
                  path, mask.channels(), mask.depth());
    const int k = card_.OutputChannels();
    double max_label = 0;
    cv::minMaxLoc(mask, nullptr, &max_label);
    PERSEUS_CHECK(max_label < k, "{}: label {} found, but the card {} has only {} classes", path,
                  max_label, card_.path, k);
    Segmentation s;
    if (mask.size() == bgr.size() || bgr.empty()) {
      s.labels = mask;
    } else {
      cv::resize(mask, s.labels, bgr.size(), 0, 0, cv::INTER_NEAREST);
    }
    s.probabilities.resize(k);
    for (int c = 0; c < k; ++c) {
      cv::Mat p;
      cv::Mat(s.labels == c).convertTo(p, CV_32F, 1.0 / 255.0);
      s.probabilities[c] = p;
    }
    return s;
  }

 private:
  PrecomputedIndex index_;
};

class PrecomputedDepthEstimator : public DepthEstimator {
 public:
  explicit PrecomputedDepthEstimator(const ModelCard& card)
      : DepthEstimator(card), index_(card, {".png", ".tif", ".tiff"}) {
    // Values in the files are millimetres (16-bit PNGs after their scale).
    card_.output_kind = OutputKind::kDepthMm;
  }

  DepthPrediction Estimate(const cv::Mat& bgr, const FrameRef& frame) override {
    const std::string& path = index_.Find(frame);
    const cv::Mat raw = cv::imread(path, cv::IMREAD_UNCHANGED);
    PERSEUS_CHECK(!raw.empty(), "{}: cannot read the depth map (corrupt file?)", path);
    PERSEUS_CHECK(raw.channels() == 1, "{}: expected a single-channel depth map, found {}", path,
                  raw.channels());
    cv::Mat mm;
    if (raw.depth() == CV_16U) {
      raw.convertTo(mm, CV_32F, card_.depth_png_scale_mm);
    } else if (raw.depth() == CV_32F) {
      mm = raw;
    } else {
      PERSEUS_THROW_INPUT(
          "{}: expected a 16-bit PNG or a 32-bit float TIFF depth map, found depth {}", path,
          raw.depth());
    }
    return DepthFromOutput(mm, card_, bgr.empty() ? mm.size() : bgr.size());
  }

 private:
  PrecomputedIndex index_;
};

}  // namespace

PrecomputedIndex::PrecomputedIndex(const ModelCard& card,
                                   const std::vector<std::string>& extensions)
    : card_(card) {
  const std::string& dir = card.model_path;
  PERSEUS_CHECK(fs::is_directory(dir),
                "{}: field 'model': the precomputed results folder {} does not exist", card.path,
                dir);
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    const std::string ext = Lower(entry.path().extension().string());
    if (std::find(extensions.begin(), extensions.end(), ext) != extensions.end()) {
      files_.push_back(entry.path().string());
    }
  }
  PERSEUS_CHECK(!files_.empty(), "{}: the precomputed results folder {} has no {} files", card.path,
                dir, extensions.front());
  std::sort(files_.begin(), files_.end(), NaturalLess);
  if (card.match == MatchBy::kTimestamp) {
    std::vector<std::pair<int64_t, std::string>> stamped;
    for (const auto& f : files_) {
      const std::string stem = fs::path(f).stem().string();
      int64_t t = 0;
      const auto [end, ec] = std::from_chars(stem.data(), stem.data() + stem.size(), t);
      PERSEUS_CHECK(ec == std::errc() && end == stem.data() + stem.size(),
                    "{}: precomputed.match is timestamp, but file {} is not named <t_ns>.<ext>",
                    card.path, f);
      stamped.emplace_back(t, f);
    }
    std::sort(stamped.begin(), stamped.end());
    files_.clear();
    for (auto& [t, f] : stamped) {
      t_ns_.push_back(t);
      files_.push_back(std::move(f));
    }
  }
}

const std::string& PrecomputedIndex::Find(const FrameRef& frame) const {
  if (card_.match == MatchBy::kIndex) {
    PERSEUS_CHECK(frame.index >= 0, "{}: precomputed results matched by index need the frame index",
                  card_.path);
    PERSEUS_CHECK(frame.index < static_cast<int64_t>(files_.size()),
                  "{}: no precomputed result for frame {}: the folder {} has {} files", card_.path,
                  frame.index, card_.model_path, files_.size());
    return files_[frame.index];
  }
  PERSEUS_CHECK(frame.t_ns >= 0,
                "{}: precomputed results matched by timestamp need the frame's t_ns", card_.path);
  const auto it = std::lower_bound(t_ns_.begin(), t_ns_.end(), frame.t_ns);
  size_t best = t_ns_.size();
  int64_t best_dt = std::numeric_limits<int64_t>::max();
  for (auto cand : {it, it == t_ns_.begin() ? t_ns_.end() : std::prev(it)}) {
    if (cand == t_ns_.end()) continue;
    const int64_t dt = std::abs(*cand - frame.t_ns);
    if (dt < best_dt) {
      best_dt = dt;
      best = static_cast<size_t>(cand - t_ns_.begin());
    }
  }
  PERSEUS_CHECK(best < files_.size() && best_dt <= card_.timestamp_tolerance_ns,
                "{}: no precomputed result within {} ns of t_ns {} in {} (nearest is {} ns away)",
                card_.path, card_.timestamp_tolerance_ns, frame.t_ns, card_.model_path, best_dt);
  return files_[best];
}

ModelCard PrecomputedFolderCard(const std::string& dir, Task task, const std::string& what,
                                double depth_png_scale_mm) {
  PERSEUS_CHECK(std::filesystem::is_directory(dir),
                "{}: {} is neither a model card (.yaml) nor a folder", what, dir);
  ModelCard card;
  card.path = dir;
  card.model_path = dir;
  card.name = "precomputed " + dir;
  card.task = task;
  card.runtime = Runtime::kPrecomputed;
  card.match = MatchBy::kIndex;
  card.depth_png_scale_mm = depth_png_scale_mm;
  card.resize_back = Interpolation::kNearest;
  if (task == Task::kDepth) {
    card.output_kind = OutputKind::kDepthMm;
  } else {
    card.output_kind = OutputKind::kProbabilities;
    static const std::array<uint8_t, 3> kPalette[] = {{0, 0, 0},     {255, 64, 64}, {64, 160, 255},
                                                      {255, 200, 0}, {64, 220, 64}, {220, 64, 255}};
    for (int k = 0; k < 6; ++k) {
      card.classes.push_back({k == 0 ? "background" : fmt::format("class_{}", k), kPalette[k]});
    }
  }
  return card;
}

std::unique_ptr<Segmenter> CreatePrecomputedSegmenter(const ModelCard& card) {
  return std::make_unique<PrecomputedSegmenter>(card);
}

std::unique_ptr<DepthEstimator> CreatePrecomputedDepthEstimator(const ModelCard& card) {
  return std::make_unique<PrecomputedDepthEstimator>(card);
}

}  // namespace perseus::models

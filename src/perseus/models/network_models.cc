// Segmenter and DepthEstimator over a Network (ONNX or TorchScript), and the factories.
#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "perseus/models/canonical_view.h"
#include "perseus/models/depth_estimator.h"
#include "perseus/models/input_blob.h"
#include "perseus/models/network.h"
#include "perseus/models/precomputed.h"
#include "perseus/models/segmenter.h"
#include "perseus/util/check.h"
#include "perseus/util/logging.h"

namespace perseus::models {
namespace {

// Plane c of a (1, C, h, w) blob, without copying.
cv::Mat Plane(const cv::Mat& blob, int c) {
  return cv::Mat(blob.size[2], blob.size[3], CV_32F, const_cast<float*>(blob.ptr<float>(0, c)));
}

NetworkOptions ToNetworkOptions(const ModelOptions& options) {
  PERSEUS_CHECK(options.Check(), "ModelOptions: num_threads must be >= 1, found {}",
                options.num_threads);
  NetworkOptions n;
  n.num_threads = options.num_threads;
  return n;
}

class NetworkSegmenter : public Segmenter {
 public:
  NetworkSegmenter(ModelCard card, std::unique_ptr<Network> net)
      : Segmenter(std::move(card)), net_(std::move(net)) {}
  Segmentation Segment(const cv::Mat& bgr, const FrameRef&) override {
    const cv::Mat out = net_->Forward(MakeInputBlob(bgr, card_));
    return SegmentationFromOutput(out, card_, bgr.size());
  }

 private:
  std::unique_ptr<Network> net_;
};

class NetworkDepthEstimator : public DepthEstimator {
 public:
  NetworkDepthEstimator(ModelCard card, std::unique_ptr<Network> net)
      : DepthEstimator(std::move(card)), net_(std::move(net)) {}
  DepthPrediction Estimate(const cv::Mat& bgr, const FrameRef&) override {
    DepthPrediction d = Predict(bgr);
    const CanonicalView view(card_, bgr.size(), camera_);
    if (!view.active()) return d;
    // The frame's own prediction keeps its detail (the canonical view of a magnified frame has
    // fewer pixels, and a mirrored surround); its scale comes from the canonical view, where
    // things have the sizes the model was trained on: the median ratio of the two, where both
    // are valid (z is the same in both views).
    const DepthPrediction c = Predict(view.ToCanonical(bgr));
    cv::Mat weight;
    c.valid.convertTo(weight, CV_32F, 1.0 / 255.0);
    const cv::Mat w = view.FromCanonical(weight);
    const cv::Mat canonical_mm = view.FromCanonical(c.depth_mm);
    std::vector<float> ratios;
    ratios.reserve(bgr.total());
    for (int y = 0; y < bgr.rows; ++y) {
      const float* wc = w.ptr<float>(y);
      const float* zc = canonical_mm.ptr<float>(y);
      const float* z = d.depth_mm.ptr<float>(y);
      const uchar* ok = d.valid.ptr<uchar>(y);
      for (int x = 0; x < bgr.cols; ++x) {
        if (ok[x] && wc[x] > 0.999f) ratios.push_back(zc[x] / z[x]);
      }
    }
    if (ratios.size() >= bgr.total() / 10) {  // else too little overlap to tell
      std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
      sum_log_ratio_ += std::log(ratios[ratios.size() / 2]);
      ++num_ratios_;
    }
    if (num_ratios_ == 0) return d;
    // One factor for the camera, the running geometric mean over the frames so far: a frame's
    // own ratio flickers (the canonical view sees fewer pixels), and a prior whose scale
    // flickers from frame to frame misleads SLAM.
    d.depth_mm *= static_cast<float>(std::exp(sum_log_ratio_ / num_ratios_));
    // Rescaling may take depths out of the card's range.
    const cv::Mat out = (d.depth_mm < card_.min_depth_mm) | (d.depth_mm > card_.max_depth_mm);
    d.num_out_of_range += cv::countNonZero(out & d.valid);
    d.valid.setTo(0, out);
    d.depth_mm.setTo(0.0f, ~d.valid);
    return d;
  }

 private:
  // The network's depth for `bgr`; with input.mirror_average, the mean (in inverse depth) of it
  // and the mirrored depth of the mirror image, valid where both are.
  DepthPrediction Predict(const cv::Mat& bgr) {
    DepthPrediction d = PredictOnce(bgr);
    if (!card_.mirror_average) return d;
    cv::Mat mirror;
    cv::flip(bgr, mirror, 1);
    DepthPrediction m = PredictOnce(mirror);
    cv::flip(m.depth_mm, m.depth_mm, 1);
    cv::flip(m.valid, m.valid, 1);
    d.num_nonfinite += m.num_nonfinite;
    d.num_out_of_range += m.num_out_of_range;
    d.valid &= m.valid;
    for (int y = 0; y < bgr.rows; ++y) {
      float* z = d.depth_mm.ptr<float>(y);
      const float* zm = m.depth_mm.ptr<float>(y);
      const uchar* ok = d.valid.ptr<uchar>(y);
      for (int x = 0; x < bgr.cols; ++x) z[x] = ok[x] ? 2.0f / (1.0f / z[x] + 1.0f / zm[x]) : 0.0f;
    }
    return d;
  }
  DepthPrediction PredictOnce(const cv::Mat& bgr) {
    const cv::Mat out = net_->Forward(MakeInputBlob(bgr, card_));
    return DepthFromOutput(Plane(out, 0), card_, bgr.size());
  }

  std::unique_ptr<Network> net_;
  double sum_log_ratio_ = 0.0;  // canonical / own scale, over the frames so far
  int num_ratios_ = 0;
};

}  // namespace

Segmentation SegmentationFromOutput(const cv::Mat& output, const ModelCard& card,
                                    cv::Size image_size) {
  const int k = card.OutputChannels();
  PERSEUS_REQUIRE(
      output.dims == 4 && output.size[0] == 1 && output.size[1] == k && output.type() == CV_32F,
      "output must be 1x{}xHxW CV_32F", k);
  const cv::Size net_size(output.size[3], output.size[2]);
  std::vector<cv::Mat> probs(k);
  for (int c = 0; c < k; ++c) probs[c] = Plane(output, c).clone();
  if (card.output_kind == OutputKind::kLogits) {
    // Numerically stable softmax over the channels.
    cv::Mat max_logit = probs[0].clone();
    for (int c = 1; c < k; ++c) cv::max(max_logit, probs[c], max_logit);
    cv::Mat sum(net_size, CV_32F, cv::Scalar(0));
    for (int c = 0; c < k; ++c) {
      cv::exp(probs[c] - max_logit, probs[c]);
      sum += probs[c];
    }
    for (int c = 0; c < k; ++c) cv::divide(probs[c], sum, probs[c]);
  }
  auto argmax = [k](const std::vector<cv::Mat>& p, cv::Size size) {
    cv::Mat labels(size, CV_8U, cv::Scalar(0));
    cv::Mat best = p[0].clone();
    for (int c = 1; c < k; ++c) {
      const cv::Mat better = p[c] > best;
      labels.setTo(c, better);
      p[c].copyTo(best, better);
    }
    return labels;
  };
  Segmentation s;
  if (net_size == image_size) {
    s.labels = argmax(probs, net_size);
    s.probabilities = std::move(probs);
  } else if (card.resize_back == Interpolation::kNearest) {
    cv::resize(argmax(probs, net_size), s.labels, image_size, 0, 0, cv::INTER_NEAREST);
    s.probabilities.resize(k);
    for (int c = 0; c < k; ++c) {
      cv::resize(probs[c], s.probabilities[c], image_size, 0, 0, cv::INTER_NEAREST);
    }
  } else {
    s.probabilities.resize(k);
    for (int c = 0; c < k; ++c) {
      cv::resize(probs[c], s.probabilities[c], image_size, 0, 0, cv::INTER_LINEAR);
    }
    s.labels = argmax(s.probabilities, image_size);
  }
  return s;
}

DepthPrediction DepthFromOutput(const cv::Mat& raw, const ModelCard& card, cv::Size image_size) {
  PERSEUS_REQUIRE(raw.dims == 2 && raw.type() == CV_32F && !raw.empty(),
                  "raw depth must be a 2-D CV_32F map");
  DepthPrediction d;
  cv::Mat mm(raw.size(), CV_32F);
  cv::Mat valid(raw.size(), CV_8U);
  const float scale = static_cast<float>(card.depth_scale);
  const float shift = static_cast<float>(card.depth_shift);
  const float lo = static_cast<float>(card.min_depth_mm);
  const float hi = static_cast<float>(card.max_depth_mm);
  for (int y = 0; y < raw.rows; ++y) {
    const float* in = raw.ptr<float>(y);
    float* out = mm.ptr<float>(y);
    uint8_t* ok = valid.ptr<uint8_t>(y);
    for (int x = 0; x < raw.cols; ++x) {
      float v = in[x];
      switch (card.output_kind) {
        case OutputKind::kDepthM:
          v *= 1000.0f;
          break;
        case OutputKind::kInverseDepth:
          v = scale / v;  // 0 → inf, counted below
          break;
        case OutputKind::kRelative:
          v = scale * v + shift;
          break;
        default:
          break;
      }
      if (!std::isfinite(v)) {
        ++d.num_nonfinite;
        out[x] = 0.0f;
        ok[x] = 0;
      } else if (v < lo || v > hi) {
        ++d.num_out_of_range;
        out[x] = 0.0f;
        ok[x] = 0;
      } else {
        out[x] = v;
        ok[x] = 255;
      }
    }
  }
  if (raw.size() == image_size) {
    d.depth_mm = mm;
    d.valid = valid;
  } else if (card.resize_back == Interpolation::kNearest) {
    cv::resize(mm, d.depth_mm, image_size, 0, 0, cv::INTER_NEAREST);
    cv::resize(valid, d.valid, image_size, 0, 0, cv::INTER_NEAREST);
  } else {
    // Normalised interpolation: average only valid neighbours, keep pixels whose interpolation
    // weight is mostly valid.
    cv::Mat weight, up_mm, up_w;
    valid.convertTo(weight, CV_32F, 1.0 / 255.0);
    cv::resize(mm, up_mm, image_size, 0, 0, cv::INTER_LINEAR);
    cv::resize(weight, up_w, image_size, 0, 0, cv::INTER_LINEAR);
    d.valid = up_w > 0.5f;
    cv::divide(up_mm, cv::max(up_w, 1e-6f), d.depth_mm);
    d.depth_mm.setTo(0.0f, ~d.valid);
  }
  return d;
}

std::unique_ptr<Segmenter> CreateSegmenter(const ModelCard& card, const ModelOptions& options) {
  card.Validate();
  PERSEUS_CHECK(card.task == Task::kSegmentation,
                "{}: field 'task': expected segmentation for a segmenter, found {}", card.path,
                ToString(card.task));
  if (card.runtime == Runtime::kPrecomputed) return CreatePrecomputedSegmenter(card);
  return std::make_unique<NetworkSegmenter>(card, LoadNetwork(card, ToNetworkOptions(options)));
}

std::unique_ptr<Segmenter> LoadSegmenter(const std::string& card_path,
                                         const ModelOptions& options) {
  return CreateSegmenter(ReadModelCard(card_path), options);
}

std::unique_ptr<DepthEstimator> CreateDepthEstimator(const ModelCard& card,
                                                     const ModelOptions& options) {
  card.Validate();
  PERSEUS_CHECK(card.task == Task::kDepth,
                "{}: field 'task': expected depth for a depth estimator, found {}", card.path,
                ToString(card.task));
  if (card.runtime == Runtime::kPrecomputed) return CreatePrecomputedDepthEstimator(card);
  return std::make_unique<NetworkDepthEstimator>(card,
                                                 LoadNetwork(card, ToNetworkOptions(options)));
}

std::unique_ptr<DepthEstimator> LoadDepthEstimator(const std::string& card_path,
                                                   const ModelOptions& options) {
  return CreateDepthEstimator(ReadModelCard(card_path), options);
}

void SetRectifiedCamera(const PinholeCamera& rectified, DepthEstimator* depth) {
  const ImageIntrinsics intrinsics{rectified.fx(), rectified.cx(), rectified.cy()};
  depth->SetCamera(intrinsics);
  const CanonicalView view(depth->card(), cv::Size(rectified.width(), rectified.height()),
                           intrinsics);
  if (view.active()) {
    PERSEUS_LOG_INFO(
        "{}: depth scale from frames resampled to its training focal length (zoom {:.3f})",
        depth->card().name, view.zoom());
  }
}

}  // namespace perseus::models

// The canonical view: a frame as the camera a learned depth model was trained for would see it.
//
// A network that infers metric depth learns the apparent size of things for one camera. A frame
// from a camera with another focal length, e.g. the same endoscope under water (a flat port
// narrows the field of view by about the refractive index) or another endoscope, shows
// everything larger or smaller than in training, and the network's depth scales with it. When the
// model card gives `input.focal_px` and the caller gives the frame's pinhole intrinsics, the frame
// can be resampled to a pinhole view with the training focal length, centred (same size; the part
// a narrower view does not fill is a mirrored continuation of the frame), and a map the model
// gives on it resampled back. z is the same in both views (same camera centre). The depth
// estimators use it for the scale of their predictions (network_models.cc).
//
//   CanonicalView view(card, bgr.size(), {fx, cx, cy});
//   cv::Mat input = view.ToCanonical(bgr);        // what the network sees
//   cv::Mat depth = view.FromCanonical(net_depth);  // back in the frame's geometry
#pragma once

#include <opencv2/core.hpp>

#include "perseus/models/model_card.h"

namespace perseus::models {

// Pinhole intrinsics of the images a model is given, in those images' pixels (fx = fy assumed:
// rectified frames have square pixels). fx = 0: unknown.
struct ImageIntrinsics {
  double fx = 0.0;
  double cx = 0.0;
  double cy = 0.0;
};

class CanonicalView {
 public:
  // Focal lengths within this relative difference are taken as equal (no resampling): the
  // training frames themselves spread by about 1% (each sequence's endoscope circle is found
  // from its frames) and resampling would only blur.
  static constexpr double kTolerance = 0.02;

  CanonicalView(const ModelCard& card, cv::Size image_size, const ImageIntrinsics& camera);

  // False when the card gives no focal length, the intrinsics are unknown, or they agree.
  bool active() const { return active_; }
  // Canonical focal over the image's: < 1 when the image is magnified against training.
  double zoom() const { return zoom_; }

  // The image (any type) resampled to the canonical view; itself when inactive.
  cv::Mat ToCanonical(const cv::Mat& image) const;
  // A CV_32F map in the canonical view back to the image's geometry (linear interpolation);
  // `fill` where the canonical view did not see the image (only when zoom > 1).
  cv::Mat FromCanonical(const cv::Mat& map, double fill = 0.0) const;

 private:
  bool active_ = false;
  double zoom_ = 1.0;
  cv::Size size_;
  cv::Matx23d image_to_canonical_;
};

}  // namespace perseus::models

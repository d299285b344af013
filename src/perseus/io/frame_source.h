// Frame sources: one interface over a video file (FFmpeg through OpenCV), an image folder
// (natural sort order), the dataset folder of DESIGN §4 (rgb/ or video.mp4 with timestamps.txt)
// and a live camera device. Every frame carries its index in the source and t_ns: from the
// dataset's timestamps, else the video container's, else index / fps.
//
//   std::unique_ptr<FrameSource> src = CreateFrameSource("data/cao");   // or video.mp4, a folder,
//   Frame f;                                                             // /dev/video0, "0"
//   while (src->Next(&f)) { ... f.image, f.t_ns, f.index ... }
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "perseus/camera/camera_model.h"

namespace perseus {

struct Frame {
  cv::Mat image;      // 8-bit BGR
  int64_t t_ns = 0;   // capture time
  int64_t index = 0;  // position in the source (before any --every sampling)
  std::string name;   // file name for image folders, "frame N" otherwise
};

struct FrameSourceOptions {
  // Keep every N-th frame (indices keep counting the source's frames).
  int every = 1;
  // Skip the first frames of the source.
  int64_t start = 0;
  // Stop after returning this many frames (-1: all).
  int64_t max_frames = -1;
  // Frame rate for t_ns when neither the dataset nor the container gives times (0: 30 fps).
  double fps = 0.0;
  bool Check() const;
};

enum class FrameSourceKind { kVideo, kImageFolder, kDataset, kCamera };

class FrameSource {
 public:
  virtual ~FrameSource() = default;

  // The next frame; false at the end of the source. Throws InputError on an unreadable image or
  // a frame whose size differs from the first one.
  virtual bool Next(Frame* frame) = 0;

  virtual FrameSourceKind kind() const = 0;
  // One line for logs ("video cao.mp4: 300 frames, 640x480, 30 fps").
  virtual std::string description() const = 0;
  // Size of the frames (known once the source is open).
  virtual cv::Size frame_size() const = 0;
  // Frames in the source before sampling (-1: unknown, e.g. a live camera; a video's count is
  // the container's estimate).
  virtual int64_t num_frames() const = 0;
  // Frames per second of the source (0: unknown).
  virtual double fps() const = 0;
};

// Opens `spec`: "/dev/videoN" or an integer → live camera; a folder → a dataset folder if it
// looks like one (perseus/io/dataset.h), else an image folder; a file → a video. Throws
// InputError with one clear line: a path that does not exist, a folder with no images, a video
// that cannot be opened or decoded, a camera that cannot be opened.
std::unique_ptr<FrameSource> CreateFrameSource(const std::string& spec,
                                               const FrameSourceOptions& options = {});

// Throws InputError unless the camera's image size is the frames' size:
// "<camera_path>: the calibration is 320x320 but the frames are 640x480 (<source>)".
void CheckCameraMatchesFrames(const CameraModel& camera, const std::string& camera_path,
                              const FrameSource& source);

}  // namespace perseus

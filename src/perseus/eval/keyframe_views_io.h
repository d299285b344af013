// Reading the keyframes of a run for segmentation precision. Two layouts of `keyframes.json`
// are read (the file sits in the run folder, as `perseus run` writes it, or in keyframes/):
//
//   { "format": "perseus-keyframes-1",              # as written by `perseus run`
//     "unit": "mm" | "slam",
//     "camera": { "width", "height", "fx", "fy", "cx", "cy" },   # SLAM input (rectified)
//     "keyframes": [ { "index": 0, "frame_index": 12, "t_ns": 480000000,
//                      "world_from_cam": [tx, ty, tz, qx, qy, qz, qw],
//                      "inv_depth": "keyframes/000000_inv_depth.tiff", ... }, ... ] }
//
// or the same with, per keyframe, "world_from_cam" as 16 numbers (row-major 4×4), its own
// "camera", and "depth" (CV_32F depth along z, map units) instead of "inv_depth". Poses are in
// the frame and unit of the run's map.ply / target.ply. An inverse-depth map of another size (the
// SLAM grid) is resized to the mask with nearest-neighbour and inverted (≤ 0 = invalid).
//
//   masks/NNNNNN.png   8-bit label map of frame `frame_index` (else `index`), 6 digits, in the
//                      keyframe camera's geometry (rectified, width × height) — not the raw
//                      fisheye image; a mask of another size is an error.
//
// The masks folder defaults to <folder of keyframes.json>/masks, else ../masks beside it (the
// pipeline writes run/keyframes/keyframes.json and run/masks/). Relative paths in the file are
// relative to the folder of keyframes.json.
#pragma once

#include <string>
#include <vector>

#include "perseus/eval/segmentation_precision.h"

namespace perseus::eval {

// `keyframes_dir` is the folder holding keyframes.json. Throws InputError naming the file and
// field for a missing or malformed file, a missing mask or one of the wrong size.
std::vector<KeyframeView> ReadKeyframeViews(const std::string& keyframes_dir,
                                            const std::string& masks_dir);

// The folder under `run_dir` that holds keyframes.json (run_dir itself or run_dir/keyframes), or
// empty when there is none.
std::string FindKeyframesFolder(const std::string& run_dir);

// Writes the second layout (keyframes.json with 4×4 poses, depth TIFFs when present, and
// masks), for tests and tools.
void WriteKeyframeViews(const std::string& keyframes_dir, const std::string& masks_dir,
                        const std::vector<KeyframeView>& views,
                        const std::vector<int>& frame_indices);

}  // namespace perseus::eval

// Reading the keyframes of a run for segmentation precision. The SLAM module's keyframe folder
// format was not fixed when this was written; this is the layout `perseus eval` expects (and the
// pipeline should write):
//
//   keyframes/keyframes.json
//     { "frame": "map",                         # the frame of the poses = that of map.ply
//       "keyframes": [
//         { "index": 12,                        # frame index in the sequence
//           "t_ns": 480000000,
//           "world_from_cam": [16 numbers, row-major 4x4, rigid, map units],
//           "camera": { "width": 384, "height": 384, "fx": .., "fy": .., "cx": .., "cy": .. },
//           "depth": "depth/000012.tiff" },     # optional, CV_32F along z, map units
//         ... ] }
//   masks/NNNNNN.png                            # 8-bit label map of frame `index` (6 digits),
//                                               # at the camera's width × height
//
// The masks folder defaults to keyframes/../masks (the run folder's). Relative depth paths are
// relative to the keyframes folder.
#pragma once

#include <string>
#include <vector>

#include "perseus/eval/segmentation_precision.h"

namespace perseus::eval {

// Throws InputError naming the file and field for a missing or malformed file, a missing mask or
// one of the wrong size.
std::vector<KeyframeView> ReadKeyframeViews(const std::string& keyframes_dir,
                                            const std::string& masks_dir);

// Writes the layout above (keyframes.json, depth TIFFs when present, and masks), for tests and
// tools.
void WriteKeyframeViews(const std::string& keyframes_dir, const std::string& masks_dir,
                        const std::vector<KeyframeView>& views,
                        const std::vector<int>& frame_indices);

}  // namespace perseus::eval

#!/usr/bin/python3
"""What a monocular camera sees of the near and the far tissue, frame by frame, on a simulated
sequence preprocessed as SLAM sees it (`perseus undistort --input DATA --camera
DATA/camera.yaml --out RECT` writes rgb/ and depth/ in the rectified geometry).

Per frame from FIRST to LAST: the share of the valid pixels nearer than NEAR mm and farther than
FAR mm (true depth), the median gray level of each, and the camera's distance from the first
frame (poses_gt.tum of the dataset). Where a BPH camera passes the bladder neck, the far bladder
stays black (gray 0-8 of 255) under an exposure set by the near walls until those walls have
left the view: the frames in which both are visible with texture are the only ones that could
tie the scale on either side together (slam/README.md, "The step at the bladder neck is not
observable").

usage: dark_gap.py DATA RECT FIRST LAST [NEAR=8] [FAR=12]
"""
import sys

import cv2
import numpy as np

from evaluate_trajectory import read_tum


def main():
    if len(sys.argv) < 5:
        print(__doc__)
        sys.exit(2)
    data, rect = sys.argv[1], sys.argv[2]
    first, last = int(sys.argv[3]), int(sys.argv[4])
    near_mm = float(sys.argv[5]) if len(sys.argv) > 5 else 8.0
    far_mm = float(sys.argv[6]) if len(sys.argv) > 6 else 12.0
    _, positions = read_tum(data + '/poses_gt.tum')  # one row per frame
    print('| frame | near share | near gray | far share | far gray | far depth (mm) '
          '| camera moved (mm) |')
    print('|---:|---:|---:|---:|---:|---:|---:|')
    for f in range(first, last + 1):
        depth = cv2.imread('%s/depth/%06d.tiff' % (rect, f), cv2.IMREAD_UNCHANGED)
        gray = cv2.imread('%s/rgb/%06d.png' % (rect, f), cv2.IMREAD_GRAYSCALE)
        if depth is None or gray is None:
            sys.exit('dark_gap: no depth/%06d.tiff or rgb/%06d.png in %s' % (f, f, rect))
        valid = np.isfinite(depth) & (depth > 0)
        near = valid & (depth < near_mm)
        far = valid & (depth > far_mm)
        n = max(1, int(valid.sum()))

        def median(mask, values):
            return '%.0f' % np.median(values[mask]) if mask.any() else '-'

        moved = np.linalg.norm(positions[f] - positions[first])
        print('| %d | %.3f | %s | %.3f | %s | %s | %.3f |' %
              (f, near.sum() / n, median(near, gray), far.sum() / n, median(far, gray),
               median(far, depth), moved))


if __name__ == '__main__':
    main()

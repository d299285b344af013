#!/usr/bin/python3
"""End-to-end check of `perseus infer` against a simulated dataset's raw ground truth: the maps
it writes (in the input frames' geometry) are compared with mask/ and depth/ inside the region the
preprocessing sees.

    perseus infer --model models/perseus_seg_cao.yaml --input DS --camera DS/camera.yaml --out OUT
    /usr/bin/python3 training/check_infer.py --dataset DS --out OUT --task seg --classes 2
"""
import argparse
import glob
import os

import cv2
import numpy as np


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dataset", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--task", choices=["seg", "depth"], required=True)
    ap.add_argument("--classes", type=int, default=2)
    a = ap.parse_args()
    inter = np.zeros(a.classes)
    union = np.zeros(a.classes)
    absrel = delta = count = 0.0
    sub = "labels" if a.task == "seg" else "depth"
    files = sorted(glob.glob(os.path.join(a.out, sub, "*")))
    for f in files:
        stem = os.path.splitext(os.path.basename(f))[0]
        pred = cv2.imread(f, cv2.IMREAD_UNCHANGED)
        if a.task == "seg":
            gt = cv2.imread(os.path.join(a.dataset, "mask", stem + ".png"), cv2.IMREAD_UNCHANGED)
            # Raw pixels the preprocessing sees: where infer wrote depth-like coverage is unknown
            # for labels, so use the pixels inside the aperture that the model's map covers.
            seen = cv2.imread(os.path.join(a.dataset, "depth", stem + ".tiff"), -1) > 0
            for c in range(1, a.classes):
                p, g = (pred == c) & seen, (gt == c) & seen
                inter[c] += (p & g).sum()
                union[c] += (p | g).sum()
        else:
            gt = cv2.imread(os.path.join(a.dataset, "depth", stem + ".tiff"), cv2.IMREAD_UNCHANGED)
            m = (pred > 0) & (gt > 0.5) & (gt < 200)
            r = pred[m] / gt[m]
            absrel += (np.abs(pred[m] - gt[m]) / gt[m]).sum()
            delta += (np.maximum(r, 1 / r) < 1.25).sum()
            count += m.sum()
    print(f"{len(files)} frames")
    if a.task == "seg":
        print("IoU per class:", [round(inter[c] / max(union[c], 1), 4) for c in range(1, a.classes)])
    else:
        print(f"AbsRel {absrel / count:.4f}  delta<1.25 {delta / count:.4f}")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""ATE of a SLAM trajectory against ground truth (both TUM files), after Sim3 and SE3 alignment
(Umeyama), matched by timestamp (nearest within 1 ms). Prints one JSON line.

With --split T (seconds, repeatable) it also aligns each piece between the split times on its own
and reports its Sim3 ATE against its own path ("pieces"): where a monocular run's scale is not
observed at one moment (BPH: the bladder stays black until the near walls have left the view),
this separates that step from the drift on either side.

usage: evaluate_trajectory.py estimate.tum poses_gt.tum [--split T ...]
"""
import json
import sys

import numpy as np


def read_tum(path):
    rows = [l.split() for l in open(path) if l.strip() and not l.startswith('#')]
    a = np.array([[float(x) for x in r[:8]] for r in rows])
    return a[:, 0], a[:, 1:4]


def umeyama(src, dst, with_scale):
    mu_s, mu_d = src.mean(0), dst.mean(0)
    xs, xd = src - mu_s, dst - mu_d
    cov = xd.T @ xs / len(src)
    u, d, vt = np.linalg.svd(cov)
    s = np.eye(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        s[2, 2] = -1
    r = u @ s @ vt
    scale = (d * np.diag(s)).sum() / xs.var(0).sum() if with_scale else 1.0
    t = mu_d - scale * r @ mu_s
    err = dst - (scale * (r @ src.T).T + t)
    return scale, float(np.sqrt((err ** 2).sum(1).mean()))


def main():
    args = sys.argv[1:]
    splits = []
    while '--split' in args:
        k = args.index('--split')
        if k + 1 >= len(args):
            sys.exit('evaluate_trajectory.py: --split needs a time in seconds')
        splits.append(float(args[k + 1]))
        del args[k:k + 2]
    if len(args) != 2:
        sys.exit(__doc__)
    te, pe = read_tum(args[0])
    tg, pg = read_tum(args[1])
    idx = np.searchsorted(tg, te)
    src, dst, times = [], [], []
    for k, t in enumerate(te):
        best = None
        for j in (idx[k] - 1, idx[k]):
            if 0 <= j < len(tg) and abs(tg[j] - t) < 1e-3:
                best = j
        if best is not None:
            src.append(pe[k])
            dst.append(pg[best])
            times.append(t)
    src, dst, times = np.array(src), np.array(dst), np.array(times)
    path = float(np.linalg.norm(np.diff(pg, axis=0), axis=1).sum())
    scale, sim3 = umeyama(src, dst, True)
    _, se3 = umeyama(src, dst, False)
    out = {"matched": len(src), "gt_frames": len(tg), "path_mm": round(path, 3),
           "ate_sim3_mm": round(sim3, 4), "ate_sim3_pct": round(100 * sim3 / path, 3),
           "ate_se3_mm": round(se3, 4), "scale_gt_per_est": round(scale, 5)}
    if splits:
        edges = [-np.inf] + sorted(splits) + [np.inf]
        out["pieces"] = []
        for lo, hi in zip(edges[:-1], edges[1:]):
            sel = (times >= lo) & (times < hi)
            if sel.sum() < 3:
                continue
            piece_path = float(np.linalg.norm(np.diff(dst[sel], axis=0), axis=1).sum())
            piece_scale, piece_sim3 = umeyama(src[sel], dst[sel], True)
            out["pieces"].append({"from_s": None if lo == -np.inf else lo,
                                  "to_s": None if hi == np.inf else hi, "matched": int(sel.sum()),
                                  "path_mm": round(piece_path, 3),
                                  "ate_sim3_mm": round(piece_sim3, 4),
                                  "ate_sim3_pct": round(100 * piece_sim3 / piece_path, 3),
                                  "scale_gt_per_est": round(piece_scale, 5)})
    print(json.dumps(out))


if __name__ == '__main__':
    main()

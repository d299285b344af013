#!/usr/bin/python3
"""Trains, evaluates and exports one PERSEUS demo model on preprocessed simulator frames.

    /usr/bin/python3 training/train.py --task seg-cao --data /tmp/perseus-train/prep --out models
    /usr/bin/python3 training/train.py --task seg-bph --data /tmp/perseus-train/prep --out models
    /usr/bin/python3 training/train.py --task depth   --data /tmp/perseus-train/prep --out models

--data holds folders made by perseus_prepare_training_data (README.md): <kind>_<seed>/ for
training, test_<kind>_<seed>/ and test_bph_sub_<seed>/ for evaluation (never trained on). The
model is evaluated exactly as the C++ side runs it: the exported ONNX file through OpenCV DNN,
on the 384x384 preprocessed frames, outputs resized back to 384x384 as the card says. The card
written next to the model records the data, the seeds and the figures.
"""
import argparse
import glob
import json
import os
import re
import time

import cv2
import numpy as np
import torch
import torch.nn.functional as F

from model_card import IMAGENET_MEAN, IMAGENET_STD, write_card
from perseus_nets import UNet, export

TASKS = {
    "seg-cao": dict(kind="cao", name="perseus_seg_cao",
                    classes=[("background", [0, 0, 0]), ("tumour", [255, 60, 60])]),
    "seg-bph": dict(kind="bph", name="perseus_seg_bph",
                    classes=[("background", [0, 0, 0]), ("left_lobe", [60, 200, 255]),
                             ("right_lobe", [255, 200, 60]), ("median_lobe", [200, 60, 255])]),
    # One depth model for both phantoms in air (it also learns from submerged sets when the data
    # has any), and one for the submerged BPH phantom only, trained on frames as the in-water
    # calibration rectifies them (card input.focal_px is then the in-water focal length).
    "depth": dict(kind=None, train=r"^(cao|bph|bph_sub)_\d+$", test=r"^test_(cao|bph)_(sub_)?\d+$",
                  focal_sets=r"^(cao|bph)_\d+$", name="perseus_depth",
                  description="PERSEUS demo metric depth (mm, z in the rectified camera) for the CAO "
                              "and BPH phantoms (simulator-trained)"),
    "depth-water": dict(kind=None, train=r"^bph_sub_\d+$", test=r"^test_bph_sub_\d+$",
                        focal_sets=r"^bph_sub_\d+$", name="perseus_depth_water",
                        description="PERSEUS demo metric depth (mm, z in the rectified camera) for "
                                    "the BPH phantom under water, through the in-water calibration "
                                    "(simulator-trained)"),
}
MAX_DEPTH_MM = 200.0


def list_sets(data, prefix_re):
    return sorted(d for d in glob.glob(os.path.join(data, "*")) if re.match(prefix_re, os.path.basename(d)))


def rectified_focal(folder):
    """fx of a prepared set's rectified camera (camera_rectified.yaml), in its pixels."""
    fs = cv2.FileStorage(os.path.join(folder, "camera_rectified.yaml"), cv2.FILE_STORAGE_READ)
    return float(fs.getNode("camera_matrix").mat()[0, 0])


def canonical_view(img, zoom):
    """The frame resampled about its centre by `zoom` (canonical / frame focal), as
    src/perseus/models/canonical_view.cc does: area shrink, sub-pixel shift, mirrored surround.
    Returns the image and the 2x3 frame -> canonical map."""
    h, w = img.shape[:2]
    cx, cy = 0.5 * (w - 1), 0.5 * (h - 1)
    m = np.array([[zoom, 0, cx - zoom * cx], [0, zoom, cy - zoom * cy]])
    if zoom < 1:
        small = cv2.resize(img, None, fx=zoom, fy=zoom, interpolation=cv2.INTER_AREA)
        sx, sy = small.shape[1] / w, small.shape[0] / h
        a = np.array([[zoom / sx, 0, m[0, 2] + zoom * (0.5 / sx - 0.5)],
                      [0, zoom / sy, m[1, 2] + zoom * (0.5 / sy - 0.5)]])
        out = cv2.warpAffine(small, a, (w, h), flags=cv2.INTER_LINEAR,
                             borderMode=cv2.BORDER_REFLECT_101)
    else:
        out = cv2.warpAffine(img, m, (w, h), flags=cv2.INTER_LINEAR,
                             borderMode=cv2.BORDER_REFLECT_101)
    return out, m


def training_focal_px(data, size, sets_re):
    """The depth model's training focal length at network size: the mean rectified fx of the
    training sets that `sets_re` names (the in-air ones for the in-air model; card
    input.focal_px; frames from another camera are resampled to it)."""
    dirs = list_sets(data, sets_re)
    full = cv2.imread(os.path.join(dirs[0], "valid.png"), cv2.IMREAD_UNCHANGED).shape[1]
    return round(float(np.mean([rectified_focal(d) for d in dirs])) * size / full, 2)


def canonical_training_set(folder, size, focal_px):
    """A submerged set's frames as the depth model sees them when perseus run takes the depth's
    scale from the canonical view (models/README.md, input.focal_px): resampled about the centre
    to the training focal length with a mirrored surround. The depth goes along (nearest) and is
    zero in the surround, which the resampling invents, so the loss ignores it."""
    data, _ = load_set(folder, size, full=True)
    full = data["img_full"].shape[2]
    zoom = focal_px * full / size / rectified_focal(folder)
    out = {"img": [], "mask": [], "depth": []}
    for img, depth in zip(data["img_full"], data["depth_full"]):
        view, m = canonical_view(img, zoom)
        d = cv2.warpAffine(depth, m, (full, full), flags=cv2.INTER_NEAREST,
                           borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        out["img"].append(cv2.resize(view, (size, size), interpolation=cv2.INTER_AREA))
        out["depth"].append(cv2.resize(d, (size, size), interpolation=cv2.INTER_NEAREST))
        out["mask"].append(np.zeros((size, size), np.uint8))
    return {k: np.stack(v) for k, v in out.items()}


def load_set(folder, size, full=True):
    """Frames at network size (image: area, as the C++ runtime resizes; targets: nearest) and,
    with `full`, at the full preprocessed size (for evaluation; training does not keep them: a
    few hundred MB per 100 frames)."""
    valid = cv2.imread(os.path.join(folder, "valid.png"), cv2.IMREAD_UNCHANGED) > 0
    out = {"img": [], "mask": [], "depth": [], "img_full": [], "mask_full": [], "depth_full": []}
    for path in sorted(glob.glob(os.path.join(folder, "rgb", "*.png"))):
        stem = os.path.splitext(os.path.basename(path))[0]
        img = cv2.imread(path, cv2.IMREAD_COLOR)
        mask = cv2.imread(os.path.join(folder, "mask", stem + ".png"), cv2.IMREAD_UNCHANGED)
        depth = cv2.imread(os.path.join(folder, "depth", stem + ".tiff"), cv2.IMREAD_UNCHANGED)
        depth = np.where(valid, depth, 0).astype(np.float32)
        if full:
            out["img_full"].append(img)
            out["mask_full"].append(mask)
            out["depth_full"].append(depth)
        out["img"].append(cv2.resize(img, (size, size), interpolation=cv2.INTER_AREA))
        out["mask"].append(cv2.resize(mask, (size, size), interpolation=cv2.INTER_NEAREST))
        out["depth"].append(cv2.resize(depth, (size, size), interpolation=cv2.INTER_NEAREST))
    return {k: np.stack(v) for k, v in out.items() if v}, valid


def normalise(img_bgr_u8):
    """N x H x W x 3 BGR uint8 -> N x 3 x H x W float tensor, as the model card says."""
    x = img_bgr_u8[..., ::-1].astype(np.float32) * np.float32(1.0 / 255.0)
    x = (x - np.array(IMAGENET_MEAN, np.float32)) / np.array(IMAGENET_STD, np.float32)
    return torch.from_numpy(np.ascontiguousarray(x.transpose(0, 3, 1, 2)))


def augment(img, mask, depth, rng, swap_lr):
    """Photometric jitter (gain, gamma, colour cast, noise) and mirroring (left/right lobes swap)."""
    n = img.shape[0]
    x = img.astype(np.float32) / 255.0
    gain = rng.uniform(0.7, 1.3, (n, 1, 1, 1)).astype(np.float32)
    gamma = rng.uniform(0.8, 1.25, (n, 1, 1, 1)).astype(np.float32)
    cast = rng.uniform(0.9, 1.1, (n, 1, 1, 3)).astype(np.float32)
    x = np.clip(np.power(np.clip(x * gain * cast, 0, 1), gamma), 0, 1)
    x = x + rng.normal(0, rng.uniform(0, 0.02), x.shape).astype(np.float32)
    img = (np.clip(x, 0, 1) * 255.0 + 0.5).astype(np.uint8)
    flip = rng.random(n) < 0.5
    img[flip] = img[flip, :, ::-1]
    mask = mask.copy()
    depth = depth.copy()
    mask[flip] = mask[flip, :, ::-1]
    depth[flip] = depth[flip, :, ::-1]
    if swap_lr:
        m = mask[flip]
        left, right = m == 1, m == 2
        m[left], m[right] = 2, 1
        mask[flip] = m
    return img, mask, depth


def seg_loss(logits, target, k):
    ce = F.cross_entropy(logits, target)
    p = logits.softmax(1)
    onehot = F.one_hot(target, k).permute(0, 3, 1, 2).float()
    inter = (p * onehot).sum((0, 2, 3))
    union = p.sum((0, 2, 3)) + onehot.sum((0, 2, 3))
    dice = 1 - ((2 * inter + 1) / (union + 1))[1:].mean()
    return ce + dice


def depth_loss(pred_mm, gt_mm, scale_weight=0.0):
    valid = (gt_mm > 0.5) & (gt_mm < MAX_DEPTH_MM)
    d_all = torch.log(pred_mm.squeeze(1).clamp_min(1e-3)) - torch.log(gt_mm.clamp_min(1e-3))
    d = d_all[valid]
    # Scale-invariant log error plus a plain L1 on log depth (the metric scale matters).
    loss = d.abs().mean() + 0.5 * torch.sqrt((d ** 2).mean() - 0.85 * d.mean() ** 2 + 1e-8)
    if scale_weight > 0:
        # Each frame's own scale error (its mean log ratio): SLAM's depth prior needs the scale
        # to agree from one keyframe to the next more than it needs per-pixel shape.
        v = valid.float()
        per_frame = (d_all * v).sum((1, 2)) / v.sum((1, 2)).clamp_min(1.0)
        loss = loss + scale_weight * per_frame.abs().mean()
    return loss


def evaluate_onnx(onnx_path, task, sets, size, k=None, focal_px=None):
    """Runs the exported model through OpenCV DNN exactly as the C++ runtime does (with
    `focal_px`, a depth model on a set whose rectified focal length differs by more than 2% takes
    its scale from the canonical view, as DepthEstimator::SetCamera does in perseus run)."""
    net = cv2.dnn.readNetFromONNX(onnx_path)

    def predict(img):
        net.setInput(normalise(cv2.resize(img, (size, size), interpolation=cv2.INTER_AREA)[None]).numpy())
        return net.forward()[0]

    results = {}
    for name, (data, valid, fx) in sets.items():
        zoom = focal_px * data["img_full"].shape[2] / size / fx if focal_px and fx else 1.0
        canonical = task.startswith("depth") and abs(zoom - 1) > 0.02
        log_ratios = []
        inter = np.zeros(k or 1)
        union = np.zeros(k or 1)
        absrel, delta, count = 0.0, 0.0, 0
        times = []
        for i in range(data["img_full"].shape[0]):
            full = data["img_full"][i]
            t = time.time()
            out = predict(full)
            times.append(time.time() - t)
            h, w = full.shape[:2]
            if task.startswith("seg"):
                z = out - out.max(0, keepdims=True)
                p = np.exp(z)
                p /= p.sum(0, keepdims=True)
                up = np.stack([cv2.resize(c, (w, h), interpolation=cv2.INTER_LINEAR) for c in p])
                pred = up.argmax(0)
                gt = data["mask_full"][i]
                for c in range(1, k):
                    a, b = (pred == c) & valid, (gt == c) & valid
                    inter[c] += (a & b).sum()
                    union[c] += (a | b).sum()
            else:
                d = cv2.resize(out[0], (w, h), interpolation=cv2.INTER_LINEAR)
                if canonical:
                    view, m = canonical_view(full, zoom)
                    c = cv2.resize(predict(view)[0], (w, h), interpolation=cv2.INTER_LINEAR)
                    back = cv2.warpAffine(c, m, (w, h), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                                          borderMode=cv2.BORDER_CONSTANT, borderValue=0)
                    ok = back > 0
                    log_ratios.append(np.log(np.median(back[ok] / d[ok])))
                    d = d * np.exp(np.mean(log_ratios))
                gt = data["depth_full"][i]
                m = valid & (gt > 0.5) & (gt < MAX_DEPTH_MM) & np.isfinite(d)
                ratio = d[m] / gt[m]
                absrel += np.abs(d[m] - gt[m]).__truediv__(gt[m]).sum()
                delta += (np.maximum(ratio, 1 / ratio) < 1.25).sum()
                count += m.sum()
        if task.startswith("seg"):
            results[name] = {"iou": [float(inter[c] / max(union[c], 1)) for c in range(1, k)]}
        else:
            results[name] = {"abs_rel": float(absrel / count), "delta_1.25": float(delta / count)}
            if canonical:
                results[name]["canonical_zoom"] = round(zoom, 3)
        results[name]["frames"] = int(data["img_full"].shape[0])
        results[name]["cv_dnn_ms"] = float(np.median(times) * 1e3)
    return results


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--task", choices=sorted(TASKS), required=True)
    ap.add_argument("--data", default="/tmp/perseus-train/prep")
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "models"))
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--channels", default="8,16,32,64")
    ap.add_argument("--stem", type=int, default=0,
                    help="channels of a stride-2 stem convolution (0: none; perseus_nets.UNet)")
    ap.add_argument("--minutes", type=float, default=8.0, help="training time budget")
    ap.add_argument("--steps", type=int, default=0,
                    help="train this many optimiser steps (schedule by step; --minutes is then a cap)")
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--crop", type=int, default=96,
                    help="train on random crops of this size (same scale) first: cheaper steps")
    ap.add_argument("--full-frac", type=float, default=0.35,
                    help="last fraction of the budget trained on whole frames")
    ap.add_argument("--lr", type=float, default=3e-3)
    ap.add_argument("--scale-weight", type=float, default=0.0,
                    help="depth: weight of each frame's mean log-depth error (its scale) in the loss")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--init", help="start from this TorchScript model (a previous run's .pt)")
    ap.add_argument("--eval-only", action="store_true",
                    help="re-evaluate the model already in --out (its card keeps the training record)")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    cv2.setNumThreads(args.threads)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    spec = TASKS[args.task]
    kind = spec["kind"]
    size = args.size
    channels = tuple(int(c) for c in args.channels.split(","))

    # Depth also trains on submerged BPH sets (bph_sub_<seed>) when there are any: each frame as
    # it is and in its canonical view (canonical_training_set).
    train_re = rf"^{kind}_\d+$" if kind else spec["train"]
    train_dirs = list_sets(args.data, train_re)
    if not train_dirs:
        raise SystemExit(f"no training folders ({train_re}) in {args.data}")
    print("train:", [os.path.basename(d) for d in train_dirs])
    name = spec["name"]
    onnx_path = os.path.join(args.out, name + ".onnx")
    ts_path = os.path.join(args.out, name + ".pt")
    k = len(spec["classes"]) if kind else None
    if args.eval_only:
        import yaml
        with open(os.path.join(args.out, name + ".yaml")) as f:
            training = yaml.safe_load(f)["training"]
    else:
        training = train_model(args, spec, kind, size, channels, train_dirs, rng, onnx_path, ts_path, k)
    evaluate_and_write_cards(args, spec, kind, size, name, onnx_path, training, k)


def train_model(args, spec, kind, size, channels, train_dirs, rng, onnx_path, ts_path, k):
    train = [load_set(d, size, full=False)[0] for d in train_dirs]
    # The in-air depth model sees submerged frames in their canonical view too (as perseus run
    # shows it frames from another camera); the in-water one sees them only as they are.
    submerged = [d for d in train_dirs if re.match(r"^bph_sub_\d+$", os.path.basename(d))]
    if submerged and args.task == "depth":
        focal_px = training_focal_px(args.data, size, spec["focal_sets"])
        train += [canonical_training_set(d, size, focal_px) for d in submerged]
        print(f"{len(submerged)} submerged sets, also in their canonical view (focal {focal_px} px)")
    img = np.concatenate([t["img"] for t in train])
    mask = np.concatenate([t["mask"] for t in train]).astype(np.int64)
    depth = np.concatenate([t["depth"] for t in train])
    del train
    n = img.shape[0]
    print(f"{n} training frames at {size}x{size}")

    if kind:
        model = UNet(k, channels=channels, stem=args.stem)
    else:
        model = UNet(1, channels=channels, out_kind="depth_mm", depth_unit_mm=20.0, stem=args.stem)
    if args.init:
        model.load_state_dict(torch.jit.load(args.init).state_dict())
        print("initialised from", args.init)
    # channels_last: oneDNN's CPU convolutions run 2-3x faster in NHWC than in NCHW here.
    model = model.to(memory_format=torch.channels_last)
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=1e-4)
    budget = args.minutes * 60.0
    start = time.time()
    step, losses = 0, []
    model.train()
    while time.time() - start < budget and (args.steps <= 0 or step < args.steps):
        idx = rng.choice(n, args.batch, replace=False)
        frac = step / args.steps if args.steps > 0 else (time.time() - start) / budget
        bi, bm, bd = img[idx], mask[idx], depth[idx]
        if args.crop < size and frac < 1.0 - args.full_frac:
            y0, x0 = rng.integers(0, size - args.crop + 1, 2)
            sl = (slice(None), slice(y0, y0 + args.crop), slice(x0, x0 + args.crop))
            bi, bm, bd = bi[sl], bm[sl], bd[sl]
        bi, bm, bd = augment(bi, bm, bd, rng, swap_lr=(kind == "bph"))
        x = normalise(bi).contiguous(memory_format=torch.channels_last)
        for g in opt.param_groups:  # cosine decay over the step (or time) budget
            g["lr"] = args.lr * 0.5 * (1 + np.cos(np.pi * min(frac, 1.0)))
        y = model(x)
        if kind:
            loss = seg_loss(y, torch.from_numpy(np.ascontiguousarray(bm)), k)
        else:
            loss = depth_loss(y, torch.from_numpy(np.ascontiguousarray(bd)), args.scale_weight)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss))
        step += 1
        if step % 50 == 0:
            print(f"step {step}  {time.time() - start:6.0f} s  loss {np.mean(losses[-50:]):.4f}", flush=True)
    train_s = time.time() - start
    model = model.to(memory_format=torch.contiguous_format)
    model.eval()

    os.makedirs(args.out, exist_ok=True)
    example = torch.zeros(1, 3, size, size)
    export(model, example, onnx_path, ts_path)

    return {
        "script": f"training/train.py --task {args.task} --size {size} --channels {args.channels} --stem {args.stem} "
                  f"--minutes {args.minutes} " + (f"--steps {args.steps} " if args.steps > 0 else "") + f"--batch {args.batch} --crop {args.crop} "
                  f"--full-frac {args.full_frac} --lr {args.lr} --seed {args.seed} --threads {args.threads}"
                  + (f" --scale-weight {args.scale_weight}" if args.scale_weight > 0 else "")
                  + (f" --init {os.path.basename(args.init)} (continued)" if args.init else ""),
        "data": "perseus simulate (640x480, real difficulty, 5 fps) -> perseus_prepare_training_data "
                "(default Preprocessor, 384x384)",
        "train_sets": [os.path.basename(d) for d in train_dirs],
        "submerged_sets": ("none" if not submerged else "each frame as it is and in its canonical view"
                           if args.task == "depth" else "each frame as it is"),
        "train_frames": int(n),
        "steps": step,
        "train_seconds": round(train_s),
        "final_loss": round(float(np.mean(losses[-50:])), 4),
        "architecture": f"U-Net, channels {list(channels)}"
                        + (f", stride-2 stem of {args.stem}" if args.stem else "")
                        + f", {sum(p.numel() for p in model.parameters())} parameters",
    }


def evaluate_and_write_cards(args, spec, kind, size, name, onnx_path, training, k):
    test_re = rf"^test_{kind}_(sub_)?\d+$" if kind else spec["test"]
    test_dirs = list_sets(args.data, test_re)
    print("test: ", [os.path.basename(d) for d in test_dirs])
    tests = {os.path.basename(d): (*load_set(d, size), rectified_focal(d)) for d in test_dirs}
    # Depth: the training camera's focal length at the network input (the mean of the training
    # sets' rectified cameras), for frames from another camera (card input.focal_px).
    focal_px = None if kind else training_focal_px(args.data, size, spec["focal_sets"])
    results = evaluate_onnx(onnx_path, args.task, tests, size, k, focal_px)
    print(json.dumps(results, indent=1))
    evaluation = {}
    for set_name, r in results.items():
        if kind:
            evaluation[set_name] = {"frames": r["frames"], **{
                f"iou_{spec['classes'][c + 1][0]}": round(v, 4) for c, v in enumerate(r["iou"])}}
        else:
            evaluation[set_name] = {"frames": r["frames"], "abs_rel": round(r["abs_rel"], 4),
                                    "delta_1.25": round(r["delta_1.25"], 4)}
            if "canonical_zoom" in r:
                evaluation[set_name]["canonical_zoom"] = r["canonical_zoom"]
    evaluation["protocol"] = ("held-out seeds, ONNX through OpenCV DNN, 384x384 preprocessed frames, "
                              "inside the valid aperture mask" + ("" if kind else
                              f", ground truth depth in (0.5, {MAX_DEPTH_MM:.0f}) mm") +
                              "; submerged sets through their in-water calibration" + ("" if kind else
                              ", the depth's scale from the canonical view (input.focal_px) where "
                              "canonical_zoom is given"))
    for runtime, fname, suffix in (("onnx", name + ".onnx", ""), ("torchscript", name + ".pt", "_ts")):
        common = dict(name=name, runtime=runtime, model=fname, width=size, height=size,
                      resize="area", resize_back="linear", training=training, evaluation=evaluation)
        if kind:
            write_card(os.path.join(args.out, name + suffix + ".yaml"), task="segmentation",
                       output_kind="logits",
                       classes=[{"name": c, "color": col} for c, col in spec["classes"]],
                       description=f"PERSEUS demo segmentation of the {kind.upper()} phantom "
                                   "(simulator-trained; labels as the simulator's)", **common)
        else:
            write_card(os.path.join(args.out, name + suffix + ".yaml"), task="depth",
                       output_kind="depth_mm", min_depth_mm=0.5, max_depth_mm=500.0,
                       focal_px=focal_px,
                       description=spec["description"], **common)
    print("wrote", os.path.join(args.out, name + ".yaml"))


if __name__ == "__main__":
    main()

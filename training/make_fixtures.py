#!/usr/bin/python3
"""Makes the committed test fixtures of src/perseus/models/testdata/: a tiny segmentation U-Net
and a tiny depth U-Net (random weights, fixed seed), each exported to ONNX and TorchScript with
its model cards, a fixed 32x32 input image and the outputs PyTorch gives for it, and an ONNX
model with an operator OpenCV 4.6 cannot import (LayerNormalization, opset 17).

    /usr/bin/python3 training/make_fixtures.py [--out src/perseus/models/testdata]
"""
import argparse
import os

import cv2
import numpy as np
import onnx
import torch
from onnx import TensorProto, helper

from model_card import IMAGENET_MEAN, IMAGENET_STD, write_card
from perseus_nets import UNet, export

SIZE = 32


def preprocess(bgr):
    """Exactly what the C++ Segmenter/DepthEstimator do for an image already at input size."""
    rgb = bgr[..., ::-1].astype(np.float32) * np.float32(1.0 / 255.0)
    x = (rgb - np.array(IMAGENET_MEAN, np.float32)) / np.array(IMAGENET_STD, np.float32)
    return torch.from_numpy(np.ascontiguousarray(x.transpose(2, 0, 1)[None]))


def randomise_bn(model, gen):
    # Non-trivial BatchNorm statistics, so folding them on export is exercised.
    for m in model.modules():
        if isinstance(m, torch.nn.BatchNorm2d):
            m.running_mean.copy_(torch.randn(m.num_features, generator=gen) * 0.1)
            m.running_var.copy_(torch.rand(m.num_features, generator=gen) + 0.5)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=os.path.join(here, "..", "src/perseus/models/testdata"))
    out = ap.parse_args().out
    os.makedirs(out, exist_ok=True)
    torch.manual_seed(6)
    torch.set_num_threads(2)
    gen = torch.Generator().manual_seed(6)

    rng = np.random.RandomState(6)
    yy, xx = np.mgrid[0:SIZE, 0:SIZE]
    img = np.stack([xx * 8, yy * 8, (xx + yy) * 4], axis=-1) + rng.randint(0, 40, (SIZE, SIZE, 3))
    img = np.clip(img, 0, 255).astype(np.uint8)
    cv2.imwrite(os.path.join(out, "tiny_input.png"), img)
    x = preprocess(cv2.imread(os.path.join(out, "tiny_input.png")))
    np.save(os.path.join(out, "tiny_input_blob.npy"), x.numpy())

    classes = [{"name": "background", "color": [0, 0, 0]},
               {"name": "tumour", "color": [255, 64, 64]},
               {"name": "lobe", "color": [64, 255, 64]}]
    seg = UNet(3, channels=(4, 8)).eval()
    randomise_bn(seg, gen)
    y = export(seg, x, os.path.join(out, "tiny_seg.onnx"), os.path.join(out, "tiny_seg.pt"))
    np.save(os.path.join(out, "tiny_seg_expected.npy"), y.numpy())
    depth = UNet(1, channels=(4, 8), out_kind="depth_mm", depth_unit_mm=20.0).eval()
    randomise_bn(depth, gen)
    y = export(depth, x, os.path.join(out, "tiny_depth.onnx"), os.path.join(out, "tiny_depth.pt"))
    np.save(os.path.join(out, "tiny_depth_expected.npy"), y.numpy())

    common = dict(width=SIZE, height=SIZE, resize="area")
    for runtime, ext, suffix in (("onnx", "onnx", ""), ("torchscript", "pt", "_ts")):
        write_card(os.path.join(out, f"tiny_seg{suffix}.yaml"), name="tiny-seg",
                   task="segmentation", runtime=runtime, model=f"tiny_seg.{ext}",
                   output_kind="logits", classes=classes, description="test fixture", **common)
        write_card(os.path.join(out, f"tiny_depth{suffix}.yaml"), name="tiny-depth",
                   task="depth", runtime=runtime, model=f"tiny_depth.{ext}",
                   output_kind="depth_mm", min_depth_mm=0.1, max_depth_mm=1000.0,
                   description="test fixture", **common)

    # An operator OpenCV 4.6's ONNX importer does not know (transformer blocks use it).
    node = helper.make_node("LayerNormalization", ["image", "gamma", "beta"], ["output"], axis=-1)
    graph = helper.make_graph(
        [node], "layernorm",
        [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, SIZE, SIZE])],
        [helper.make_tensor_value_info("output", TensorProto.FLOAT, [1, 3, SIZE, SIZE])],
        [helper.make_tensor("gamma", TensorProto.FLOAT, [SIZE], [1.0] * SIZE),
         helper.make_tensor("beta", TensorProto.FLOAT, [SIZE], [0.0] * SIZE)])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    onnx.checker.check_model(model)
    onnx.save(model, os.path.join(out, "layernorm_op.onnx"))
    write_card(os.path.join(out, "layernorm_op.yaml"), name="layernorm-op", task="segmentation",
               runtime="onnx", model="layernorm_op.onnx", output_kind="logits",
               classes=classes, description="test fixture: unsupported op", **common)
    print("fixtures written to", os.path.abspath(out))


if __name__ == "__main__":
    main()

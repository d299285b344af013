"""Small networks for PERSEUS: a U-Net used both for segmentation (K logits) and for metric
depth (one channel, exp-activated, in millimetres).

Only operators that OpenCV 4.6's ONNX importer supports are used: Conv (BatchNorm is folded
into it on export; stride 2 in the stem), Relu, MaxPool, Resize (bilinear, half-pixel), Concat,
Exp, Mul. Keep it so: see README.md, "Export settings that OpenCV 4.6 accepts".
"""
import torch
import torch.nn as nn
import torch.nn.functional as F


def conv_block(cin, cout):
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True),
        nn.Conv2d(cout, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class UNet(nn.Module):
    """U-Net with len(channels) levels. out_kind: 'logits' (K channels) or 'depth_mm' (one
    channel, depth = depth_unit_mm * exp(x), always positive).

    stem > 0 puts a stride-2 convolution with that many channels in front: the U-Net then runs at
    half the input resolution and its output is upsampled (bilinear) back to the input size. On
    OpenCV DNN's CPU path the full-resolution layers cost most of the time while adding the least,
    so a stem buys wider layers (and a receptive field twice as large) for less time."""

    def __init__(self, out_channels, channels=(16, 32, 64), out_kind="logits", depth_unit_mm=20.0,
                 stem=0):
        super().__init__()
        self.out_kind = out_kind
        self.depth_unit_mm = float(depth_unit_mm)
        self.stem = None
        cin = 3
        if stem > 0:
            self.stem = nn.Sequential(nn.Conv2d(3, stem, 3, stride=2, padding=1, bias=False),
                                      nn.BatchNorm2d(stem), nn.ReLU(inplace=True))
            cin = stem
        self.down = nn.ModuleList()
        for c in channels:
            self.down.append(conv_block(cin, c))
            cin = c
        self.up = nn.ModuleList()
        for c in reversed(channels[:-1]):
            self.up.append(conv_block(cin + c, c))
            cin = c
        self.head = nn.Conv2d(cin, out_channels, 1)

    def forward(self, x):
        if self.stem is not None:
            x = self.stem(x)
        skips = []
        for i, block in enumerate(self.down):
            if i > 0:
                x = F.max_pool2d(x, 2)
            x = block(x)
            skips.append(x)
        for block, skip in zip(self.up, reversed(skips[:-1])):
            x = F.interpolate(x, scale_factor=2.0, mode="bilinear", align_corners=False)
            x = block(torch.cat([x, skip], dim=1))
        x = self.head(x)
        if self.stem is not None:
            x = F.interpolate(x, scale_factor=2.0, mode="bilinear", align_corners=False)
        if self.out_kind == "depth_mm":
            x = torch.exp(x) * self.depth_unit_mm
        return x


def inline_constant_identities(onnx_path):
    """torch.onnx shares identical constant tensors (e.g. equal folded BatchNorm biases) through
    Identity nodes, which OpenCV 4.6's importer rejects; give each its own initializer."""
    import onnx
    m = onnx.load(onnx_path)
    inits = {t.name: t for t in m.graph.initializer}
    keep = []
    for node in m.graph.node:
        if node.op_type == "Identity" and node.input[0] in inits:
            t = onnx.TensorProto()
            t.CopyFrom(inits[node.input[0]])
            t.name = node.output[0]
            m.graph.initializer.append(t)
        else:
            keep.append(node)
    del m.graph.node[:]
    m.graph.node.extend(keep)
    onnx.checker.check_model(m)
    onnx.save(m, onnx_path)


def export(model, example, onnx_path, ts_path, input_name="image", output_name="output"):
    """Exports to ONNX (opset 11, static shapes, BatchNorm folded, constant folding) and to
    TorchScript (traced) with the input/output shapes recorded as an extra file that the C++
    loader checks against the model card."""
    import json
    model.eval()
    with torch.no_grad():
        out = model(example)
        torch.onnx.export(model, example, onnx_path, opset_version=11, input_names=[input_name],
                          output_names=[output_name], do_constant_folding=True,
                          training=torch.onnx.TrainingMode.EVAL, dynamic_axes=None)
        inline_constant_identities(onnx_path)
        traced = torch.jit.trace(model, example)
        extra = {"perseus_io.json": json.dumps({"input_shape": list(example.shape),
                                                 "output_shape": list(out.shape)})}
        torch.jit.save(traced, ts_path, _extra_files=extra)
    return out

"""Writes PERSEUS model cards (YAML, read by src/perseus/models/model_card.h)."""
import json

IMAGENET_MEAN = [0.485, 0.456, 0.406]
IMAGENET_STD = [0.229, 0.224, 0.225]


def _flow(v):
    # JSON is valid YAML flow style; it keeps lists and maps on one line.
    return json.dumps(v)


def write_card(path, *, name, task, runtime, model, width, height, output_kind, classes=None,
               color_order="RGB", mean=IMAGENET_MEAN, std=IMAGENET_STD, scale=1.0 / 255.0,
               resize="area", resize_back="linear", depth_scale=1.0, depth_shift=0.0,
               min_depth_mm=0.1, max_depth_mm=1000.0, description="", evaluation=None,
               training=None, focal_px=None):
    lines = [
        "# PERSEUS model card (src/perseus/models/model_card.h describes every field).",
        "format: perseus-model-card-1",
        f"name: {name}",
    ]
    if description:
        lines.append(f"description: {_flow(description)}")
    lines += [
        f"task: {task}",
        f"runtime: {runtime}",
        f"model: {model}",
        "input:",
        f"  width: {width}",
        f"  height: {height}",
        "  layout: NCHW",
        f"  color_order: {color_order}",
        f"  scale: {scale!r}",
        f"  mean: {_flow(mean)}",
        f"  std: {_flow(std)}",
        f"  resize: {resize}",
    ] + ([f"  focal_px: {focal_px!r}"] if focal_px else []) + [
        "output:",
        f"  kind: {output_kind}",
    ]
    if task == "segmentation":
        lines.append("  classes:")
        for c in classes:
            lines.append(f"    - {{name: {c['name']}, color: {_flow(c['color'])}}}")
    else:
        lines += [f"  scale: {depth_scale!r}", f"  shift: {depth_shift!r}",
                  f"  min_depth_mm: {min_depth_mm!r}", f"  max_depth_mm: {max_depth_mm!r}"]
    lines.append(f"  resize_back: {resize_back}")
    for key, value in (("training", training), ("evaluation", evaluation)):
        if value:
            lines.append(f"{key}:")
            for k, v in value.items():
                lines.append(f"  {k}: {_flow(v)}")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")

# PERSEUS model card (src/perseus/models/model_card.h describes every field).
format: perseus-model-card-1
name: tiny-depth
description: "test fixture"
task: depth
runtime: torchscript
model: tiny_depth.pt
input:
  width: 32
  height: 32
  layout: NCHW
  color_order: RGB
  scale: 0.00392156862745098
  mean: [0.485, 0.456, 0.406]
  std: [0.229, 0.224, 0.225]
  resize: area
output:
  kind: depth_mm
  scale: 1.0
  shift: 0.0
  min_depth_mm: 0.1
  max_depth_mm: 1000.0
  resize_back: linear

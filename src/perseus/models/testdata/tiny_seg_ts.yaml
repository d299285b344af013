# PERSEUS model card (src/perseus/models/model_card.h describes every field).
format: perseus-model-card-1
name: tiny-seg
description: "test fixture"
task: segmentation
runtime: torchscript
model: tiny_seg.pt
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
  kind: logits
  classes:
    - {name: background, color: [0, 0, 0]}
    - {name: tumour, color: [255, 64, 64]}
    - {name: lobe, color: [64, 255, 64]}
  resize_back: linear

# PERSEUS model card (src/perseus/models/model_card.h describes every field).
format: perseus-model-card-1
name: perseus_seg_bph
description: "PERSEUS demo segmentation of the BPH phantom (simulator-trained; labels as the simulator's)"
task: segmentation
runtime: torchscript
model: perseus_seg_bph.pt
input:
  width: 128
  height: 128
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
    - {name: left_lobe, color: [60, 200, 255]}
    - {name: right_lobe, color: [255, 200, 60]}
    - {name: median_lobe, color: [200, 60, 255]}
  resize_back: linear
training:
  script: "training/train.py --task seg-bph --size 128 --channels 16,32,64,128 --stem 16 --minutes 30.0 --batch 16 --crop 96 --full-frac 0.3 --lr 0.003 --seed 0 --threads 1"
  data: "perseus simulate (640x480, real difficulty, 5 fps) -> perseus_prepare_training_data (default Preprocessor, 384x384)"
  train_sets: ["bph_1", "bph_10", "bph_12", "bph_3", "bph_5", "bph_6", "bph_8", "bph_9"]
  train_frames: 800
  steps: 8458
  train_seconds: 1800
  final_loss: 0.04
  architecture: "U-Net, channels [16, 32, 64, 128], stride-2 stem of 16, 490388 parameters"
evaluation:
  test_bph_101: {"frames": 50, "iou_left_lobe": 0.9846, "iou_right_lobe": 0.9861, "iou_median_lobe": 0.8443}
  test_bph_102: {"frames": 50, "iou_left_lobe": 0.9806, "iou_right_lobe": 0.9743, "iou_median_lobe": 0.8049}
  test_bph_sub_103: {"frames": 50, "iou_left_lobe": 0.964, "iou_right_lobe": 0.9704, "iou_median_lobe": 0.7392}
  test_bph_sub_106: {"frames": 50, "iou_left_lobe": 0.9663, "iou_right_lobe": 0.9555, "iou_median_lobe": 0.667}
  protocol: "held-out seeds, ONNX through OpenCV DNN, 384x384 preprocessed frames, inside the valid aperture mask; submerged sets through their in-water calibration"

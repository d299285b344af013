# PERSEUS model card (src/perseus/models/model_card.h describes every field).
format: perseus-model-card-1
name: perseus_seg_cao
description: "PERSEUS demo segmentation of the CAO phantom (simulator-trained; labels as the simulator's)"
task: segmentation
runtime: onnx
model: perseus_seg_cao.onnx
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
    - {name: tumour, color: [255, 60, 60]}
  resize_back: linear
training:
  script: "training/train.py --task seg-cao --size 128 --channels 16,32,64,128 --stem 16 --minutes 28.0 --batch 16 --crop 96 --full-frac 0.3 --lr 0.003 --seed 0 --threads 1"
  data: "perseus simulate (640x480, real difficulty, 5 fps) -> perseus_prepare_training_data (default Preprocessor, 384x384)"
  train_sets: ["cao_1", "cao_10", "cao_11", "cao_12", "cao_2", "cao_3", "cao_4", "cao_5", "cao_6", "cao_7", "cao_8", "cao_9"]
  train_frames: 1200
  steps: 6285
  train_seconds: 1680
  final_loss: 0.0424
  architecture: "U-Net, channels [16, 32, 64, 128], stride-2 stem of 16, 490354 parameters"
evaluation:
  test_cao_101: {"frames": 50, "iou_tumour": 0.9224}
  test_cao_102: {"frames": 50, "iou_tumour": 0.9536}
  protocol: "held-out seeds, ONNX through OpenCV DNN, 384x384 preprocessed frames, inside the valid aperture mask"

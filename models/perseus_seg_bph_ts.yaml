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
  script: "training/train.py --task seg-bph --size 128 --channels 8,16,32,64 --minutes 22.0 --batch 16 --crop 96 --full-frac 0.25 --lr 0.002 --seed 0 --threads 1 --init perseus_seg_bph.pt (continued)"
  data: "perseus simulate (640x480, real difficulty, 5 fps) -> perseus_prepare_training_data (default Preprocessor, 384x384)"
  train_sets: ["bph_1", "bph_3", "bph_5", "bph_6"]
  train_frames: 400
  steps: 4734
  train_seconds: 1320
  final_loss: 0.0913
  architecture: "U-Net, channels [8, 16, 32, 64], 122492 parameters"
evaluation:
  test_bph_101: {"frames": 50, "iou_left_lobe": 0.9562, "iou_right_lobe": 0.9443, "iou_median_lobe": 0.786}
  test_bph_102: {"frames": 50, "iou_left_lobe": 0.8584, "iou_right_lobe": 0.9161, "iou_median_lobe": 0.7098}
  test_bph_sub_103: {"frames": 50, "iou_left_lobe": 0.9453, "iou_right_lobe": 0.9732, "iou_median_lobe": 0.7897}
  test_bph_sub_106: {"frames": 50, "iou_left_lobe": 0.8348, "iou_right_lobe": 0.861, "iou_median_lobe": 0.6869}
  protocol: "held-out seeds, ONNX through OpenCV DNN, 384x384 preprocessed frames, inside the valid aperture mask"

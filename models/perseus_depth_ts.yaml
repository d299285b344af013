# PERSEUS model card (src/perseus/models/model_card.h describes every field).
format: perseus-model-card-1
name: perseus_depth
description: "PERSEUS demo metric depth (mm, z in the rectified camera) for the CAO and BPH phantoms (simulator-trained)"
task: depth
runtime: torchscript
model: perseus_depth.pt
input:
  width: 128
  height: 128
  layout: NCHW
  color_order: RGB
  scale: 0.00392156862745098
  mean: [0.485, 0.456, 0.406]
  std: [0.229, 0.224, 0.225]
  resize: area
  focal_px: 55.72
output:
  kind: depth_mm
  scale: 1.0
  shift: 0.0
  min_depth_mm: 0.5
  max_depth_mm: 500.0
  resize_back: linear
training:
  script: "training/train.py --task depth --size 128 --channels 8,16,32,64 --minutes 55.0 --batch 16 --crop 96 --full-frac 0.25 --lr 0.002 --seed 0 --threads 1 --init perseus_depth.pt (continued)"
  data: "perseus simulate (640x480, real difficulty, 5 fps) -> perseus_prepare_training_data (default Preprocessor, 384x384)"
  train_sets: ["bph_1", "bph_10", "bph_12", "bph_3", "bph_5", "bph_6", "bph_8", "bph_9", "cao_1", "cao_10", "cao_11", "cao_12", "cao_2", "cao_3", "cao_4", "cao_5", "cao_6", "cao_7", "cao_8", "cao_9"]
  train_frames: 2000
  steps: 11493
  train_seconds: 3300
  final_loss: 0.1057
  architecture: "U-Net, channels [8, 16, 32, 64], 122465 parameters"
evaluation:
  test_bph_101: {"frames": 50, "abs_rel": 0.105, "delta_1.25": 0.9116}
  test_bph_102: {"frames": 50, "abs_rel": 0.0968, "delta_1.25": 0.9367}
  test_bph_sub_103: {"frames": 50, "abs_rel": 0.148, "delta_1.25": 0.8179, "canonical_zoom": 0.511}
  test_bph_sub_106: {"frames": 50, "abs_rel": 0.1627, "delta_1.25": 0.7477, "canonical_zoom": 0.512}
  test_cao_101: {"frames": 50, "abs_rel": 0.0676, "delta_1.25": 0.977}
  test_cao_102: {"frames": 50, "abs_rel": 0.0914, "delta_1.25": 0.9221}
  protocol: "held-out seeds, ONNX through OpenCV DNN, 384x384 preprocessed frames, inside the valid aperture mask, ground truth depth in (0.5, 200) mm; submerged sets through their in-water calibration, the depth's scale from the canonical view (input.focal_px) where canonical_zoom is given"

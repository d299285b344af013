# PERSEUS model card (src/perseus/models/model_card.h describes every field).
format: perseus-model-card-1
name: perseus_depth
description: "PERSEUS demo metric depth (mm, z in the rectified camera) for the CAO and BPH phantoms (simulator-trained)"
task: depth
runtime: onnx
model: perseus_depth.onnx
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
  script: "training/train.py --task depth --size 128 --channels 16,32,64,128 --stem 16 --minutes 55.0 --batch 16 --crop 96 --full-frac 0.3 --lr 0.003 --seed 0 --threads 2 --scale-weight 0.5"
  data: "perseus simulate (640x480, real difficulty, 5 fps) -> perseus_prepare_training_data (default Preprocessor, 384x384)"
  train_sets: ["bph_1", "bph_10", "bph_12", "bph_14", "bph_15", "bph_16", "bph_17", "bph_20", "bph_21", "bph_22", "bph_24", "bph_25", "bph_26", "bph_27", "bph_29", "bph_3", "bph_30", "bph_31", "bph_32", "bph_33", "bph_35", "bph_36", "bph_38", "bph_40", "bph_5", "bph_6", "bph_8", "bph_9", "cao_1", "cao_10", "cao_11", "cao_12", "cao_13", "cao_14", "cao_15", "cao_16", "cao_17", "cao_18", "cao_19", "cao_2", "cao_20", "cao_21", "cao_22", "cao_23", "cao_24", "cao_25", "cao_26", "cao_27", "cao_28", "cao_29", "cao_3", "cao_30", "cao_31", "cao_32", "cao_33", "cao_34", "cao_35", "cao_36", "cao_37", "cao_38", "cao_39", "cao_4", "cao_40", "cao_5", "cao_6", "cao_7", "cao_8", "cao_9"]
  train_frames: 6800
  steps: 42237
  train_seconds: 3300
  final_loss: 0.0751
  architecture: "U-Net, channels [16, 32, 64, 128], stride-2 stem of 16, 490337 parameters"
evaluation:
  test_bph_101: {"frames": 50, "abs_rel": 0.0762, "delta_1.25": 0.9781}
  test_bph_102: {"frames": 50, "abs_rel": 0.0549, "delta_1.25": 0.9801}
  test_bph_sub_103: {"frames": 50, "abs_rel": 0.1424, "delta_1.25": 0.7832, "canonical_zoom": 0.511}
  test_bph_sub_106: {"frames": 50, "abs_rel": 0.2046, "delta_1.25": 0.4619, "canonical_zoom": 0.512}
  test_cao_101: {"frames": 50, "abs_rel": 0.0587, "delta_1.25": 0.9884}
  test_cao_102: {"frames": 50, "abs_rel": 0.0642, "delta_1.25": 0.9679}
  protocol: "held-out seeds, ONNX through OpenCV DNN, 384x384 preprocessed frames, inside the valid aperture mask, ground truth depth in (0.5, 200) mm; submerged sets through their in-water calibration, the depth's scale from the canonical view (input.focal_px) where canonical_zoom is given"

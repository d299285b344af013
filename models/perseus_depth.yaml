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
output:
  kind: depth_mm
  scale: 1.0
  shift: 0.0
  min_depth_mm: 0.5
  max_depth_mm: 500.0
  resize_back: linear
training:
  script: "training/train.py --task depth --size 128 --channels 8,16,32,64 --minutes 40.0 --batch 16 --crop 96 --full-frac 0.25 --lr 0.002 --seed 0 --threads 1 --init perseus_depth.pt (continued)"
  data: "perseus simulate (640x480, real difficulty, 5 fps) -> perseus_prepare_training_data (default Preprocessor, 384x384)"
  train_sets: ["bph_1", "bph_3", "bph_5", "bph_6", "cao_1", "cao_2", "cao_3", "cao_4", "cao_5", "cao_6"]
  train_frames: 1000
  steps: 10717
  train_seconds: 2400
  final_loss: 0.1053
  architecture: "U-Net, channels [8, 16, 32, 64], 122465 parameters"
evaluation:
  test_bph_101: {"frames": 50, "abs_rel": 0.1046, "delta_1.25": 0.9069}
  test_bph_102: {"frames": 50, "abs_rel": 0.1138, "delta_1.25": 0.8907}
  test_bph_sub_103: {"frames": 50, "abs_rel": 0.306, "delta_1.25": 0.1473}
  test_bph_sub_106: {"frames": 50, "abs_rel": 0.3473, "delta_1.25": 0.0991}
  test_cao_101: {"frames": 50, "abs_rel": 0.087, "delta_1.25": 0.9493}
  test_cao_102: {"frames": 50, "abs_rel": 0.0998, "delta_1.25": 0.9057}
  protocol: "held-out seeds, ONNX through OpenCV DNN, 384x384 preprocessed frames, inside the valid aperture mask, ground truth depth in (0.5, 200) mm"

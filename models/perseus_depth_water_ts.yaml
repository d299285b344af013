# PERSEUS model card (src/perseus/models/model_card.h describes every field).
format: perseus-model-card-1
name: perseus_depth_water
description: "PERSEUS demo metric depth (mm, z in the rectified camera) for the BPH phantom under water, through the in-water calibration (simulator-trained)"
task: depth
runtime: torchscript
model: perseus_depth_water.pt
input:
  width: 128
  height: 128
  layout: NCHW
  color_order: RGB
  scale: 0.00392156862745098
  mean: [0.485, 0.456, 0.406]
  std: [0.229, 0.224, 0.225]
  resize: area
  focal_px: 108.86
output:
  kind: depth_mm
  scale: 1.0
  shift: 0.0
  min_depth_mm: 0.5
  max_depth_mm: 500.0
  resize_back: linear
training:
  script: "training/train.py --task depth-water --size 128 --channels 16,32,64,128 --stem 16 --minutes 45.0 --batch 16 --crop 96 --full-frac 0.3 --lr 0.001 --seed 0 --threads 2 --scale-weight 0.5 --init perseus_depth.pt (continued)"
  data: "perseus simulate (640x480, real difficulty, 5 fps) -> perseus_prepare_training_data (default Preprocessor, 384x384)"
  train_sets: ["bph_sub_201", "bph_sub_203", "bph_sub_204", "bph_sub_205", "bph_sub_206", "bph_sub_207", "bph_sub_208", "bph_sub_209", "bph_sub_210", "bph_sub_211", "bph_sub_212", "bph_sub_213", "bph_sub_214", "bph_sub_215", "bph_sub_216", "bph_sub_218", "bph_sub_219", "bph_sub_220", "bph_sub_221", "bph_sub_222", "bph_sub_223", "bph_sub_224", "bph_sub_226", "bph_sub_227", "bph_sub_229", "bph_sub_231", "bph_sub_232", "bph_sub_233", "bph_sub_234", "bph_sub_236", "bph_sub_238", "bph_sub_239", "bph_sub_240", "bph_sub_241", "bph_sub_243", "bph_sub_244", "bph_sub_245", "bph_sub_246", "bph_sub_247", "bph_sub_248", "bph_sub_249", "bph_sub_250"]
  submerged_sets: "each frame as it is"
  train_frames: 4200
  steps: 18560
  train_seconds: 2700
  final_loss: 0.0876
  architecture: "U-Net, channels [16, 32, 64, 128], stride-2 stem of 16, 490337 parameters"
evaluation:
  test_bph_sub_103: {"frames": 50, "abs_rel": 0.0663, "delta_1.25": 0.9738}
  test_bph_sub_106: {"frames": 50, "abs_rel": 0.0497, "delta_1.25": 0.9841}
  protocol: "held-out seeds, ONNX through OpenCV DNN, 384x384 preprocessed frames, inside the valid aperture mask, ground truth depth in (0.5, 200) mm; submerged sets through their in-water calibration, the depth's scale from the canonical view (input.focal_px) where canonical_zoom is given"

perseus_module(NAME camera
  SRCS camera_model.cc calibration_io.cc
  DEPS perseus::geometry opencv_core)

perseus_test(NAME camera SRCS camera_model_test.cc calibration_io_test.cc
  DEPS perseus::camera opencv_calib3d)

perseus_module(NAME camera
  SRCS camera_model.cc calibration_io.cc preprocessor.cc calibration.cc
  DEPS perseus::geometry opencv_core opencv_imgproc opencv_calib3d)

perseus_test(NAME camera SRCS camera_model_test.cc calibration_io_test.cc
  DEPS perseus::camera opencv_calib3d)
perseus_test(NAME preprocessor SRCS preprocessor_test.cc DEPS perseus::camera)
perseus_test(NAME calibration SRCS calibration_test.cc DEPS perseus::camera opencv_imgcodecs)
perseus_benchmark(SRCS preprocessor_benchmark.cc DEPS perseus::camera)
# The issue's test on the simulator's calibration images (a test-only dependency on sim, which
# is defined later; CMake resolves the target at generation time).
perseus_test(NAME calibration_sim SRCS calibration_sim_test.cc DEPS perseus::camera perseus::sim)

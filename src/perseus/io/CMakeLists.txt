perseus_module(NAME io
  SRCS point_cloud_io.cc robot_log_io.cc trajectory_io.cc transform_io.cc
       frame_source.cc dataset.cc yaml_file.cc
  DEPS perseus::camera opencv_core opencv_imgcodecs opencv_videoio yaml-cpp)

perseus_test(NAME io
  SRCS point_cloud_io_test.cc trajectory_io_test.cc robot_log_io_test.cc transform_io_test.cc
       yaml_file_test.cc
  DEPS perseus::io)
perseus_test(NAME frame_source SRCS frame_source_test.cc dataset_test.cc DEPS perseus::io)

perseus_module(NAME slam
  SRCS dense_ba.cc correspondence.cc synthetic_scene.cc slam.cc
  DEPS perseus::camera perseus::geometry perseus::util TBB::tbb opencv_core opencv_imgproc
       opencv_video opencv_optflow)

perseus_test(NAME dense_ba SRCS dense_ba_test.cc DEPS perseus::slam)
perseus_test(NAME correspondence SRCS correspondence_test.cc DEPS perseus::slam)
perseus_test(NAME slam SRCS slam_test.cc DEPS perseus::slam)
perseus_benchmark(SRCS slam_benchmark.cc DEPS perseus::slam)

# Diagnostic: the correspondence's bias at the true geometry of a simulated sequence (README).
add_executable(perseus_slam_flow_bias benchmark/flow_bias_main.cc)
target_link_libraries(perseus_slam_flow_bias PRIVATE perseus::slam perseus::io)

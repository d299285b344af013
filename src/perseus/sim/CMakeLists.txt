perseus_module(NAME sim
  SRCS noise.cc phantom.cc surface_index.cc renderer.cc camera_path.cc checkerboard.cc dataset.cc
  DEPS perseus::io perseus::camera perseus::geometry perseus::util opencv_core opencv_imgproc
       opencv_imgcodecs opencv_videoio
  PRIVATE_DEPS embree TBB::tbb yaml-cpp)

perseus_test(NAME sim SRCS phantom_test.cc renderer_test.cc checkerboard_test.cc dataset_test.cc
  DEPS perseus::sim opencv_calib3d)
perseus_benchmark(SRCS sim_benchmark.cc DEPS perseus::sim)

# Renders the docs contact sheet (and quick previews while working on the renderer).
add_executable(perseus_sim_contact_sheet contact_sheet_main.cc)
target_link_libraries(perseus_sim_contact_sheet PRIVATE perseus::sim)

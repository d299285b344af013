perseus_module(NAME sim
  SRCS noise.cc phantom.cc surface_index.cc renderer.cc camera_path.cc checkerboard.cc dataset.cc
       depth_corruption.cc
  DEPS perseus::io perseus::camera perseus::geometry perseus::util opencv_core opencv_imgproc
       opencv_imgcodecs opencv_videoio
  PRIVATE_DEPS embree TBB::tbb yaml-cpp)

perseus_test(NAME sim SRCS phantom_test.cc renderer_test.cc checkerboard_test.cc dataset_test.cc
  depth_corruption_test.cc
  DEPS perseus::sim opencv_calib3d)
perseus_benchmark(SRCS sim_benchmark.cc DEPS perseus::sim)

# Renders the docs contact sheet (and quick previews while working on the renderer).
add_executable(perseus_sim_contact_sheet contact_sheet_main.cc)
target_link_libraries(perseus_sim_contact_sheet PRIVATE perseus::sim)

# The command line: a small dataset, and one clear error per bad option.
if(PERSEUS_BUILD_TESTS)
  set(sim_cli_out ${PROJECT_BINARY_DIR}/test_output/cli_simulate)
  add_test(NAME cli_simulate_small_bph_submerged_video
    COMMAND perseus simulate --phantom bph --submerged --frames 4 --size 160x120
            --mesh-spacing 0.8 --calib-images 1 --video --overwrite --out ${sim_cli_out})
  add_test(NAME cli_simulate_unknown_phantom_fails
    COMMAND perseus simulate --phantom liver --out ${sim_cli_out}_bad)
  set_tests_properties(cli_simulate_unknown_phantom_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "error: phantom: expected 'cao' or 'bph', found 'liver'")
  add_test(NAME cli_simulate_zero_frames_fails
    COMMAND perseus simulate --frames 0 --out ${sim_cli_out}_bad)
  set_tests_properties(cli_simulate_zero_frames_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "error: simulate: --frames must be at least 1")
  add_test(NAME cli_simulate_bad_size_fails
    COMMAND perseus simulate --size 640by480 --out ${sim_cli_out}_bad)
  set_tests_properties(cli_simulate_bad_size_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "error: simulate: --size: expected WIDTHxHEIGHT")
  add_test(NAME cli_simulate_unwritable_output_fails
    COMMAND perseus simulate --frames 2 --size 160x120 --out /proc/perseus_no_such/out)
  set_tests_properties(cli_simulate_unwritable_output_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "error: ")
endif()

perseus_module(NAME eval
  SRCS surface_metrics.cc trajectory_metrics.cc segmentation_precision.cc placement.cc timing.cc
       heatmap.cc keyframe_views_io.cc surface_in_view.cc evaluate.cc
  DEPS perseus::registration perseus::mapping perseus::io perseus::camera perseus::geometry opencv_core
  PRIVATE_DEPS TBB::tbb nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs yaml-cpp)

perseus_test(NAME eval
  SRCS surface_metrics_test.cc trajectory_metrics_test.cc segmentation_precision_test.cc
       placement_test.cc timing_test.cc evaluate_test.cc
       surface_in_view_test.cc
  DEPS perseus::eval opencv_imgcodecs opencv_imgproc nlohmann_json::nlohmann_json)
perseus_benchmark(SRCS eval_benchmark.cc DEPS perseus::eval)
# On the simulator's ground truth (needs the sim module, layer 4; tests may link it).
if(TARGET perseus_sim)
  perseus_test(NAME sim_ground_truth SRCS sim_ground_truth_test.cc DEPS perseus::eval perseus::sim)
endif()

# CLI tests: a generated fixture, then `perseus eval` on it (the perseus target is defined in
# apps/perseus, which is processed later; add_test resolves target names at generation time).
if(PERSEUS_BUILD_TESTS)
  add_executable(perseus_eval_make_fixture make_eval_fixture.cc)
  target_link_libraries(perseus_eval_make_fixture PRIVATE perseus::io)
  set(fixture ${CMAKE_CURRENT_BINARY_DIR}/cli_fixture)
  add_test(NAME cli_eval_fixture COMMAND perseus_eval_make_fixture ${fixture})
  set_tests_properties(cli_eval_fixture PROPERTIES FIXTURES_SETUP eval_cli)
  add_test(NAME cli_eval_two_runs
    COMMAND perseus eval --run exact=${fixture}/exact --run offset=${fixture}/offset
            --ct ${fixture}/ct_surface.ply --ct-target ${fixture}/ct_target.ply
            --gt ${fixture}/poses_gt.tum --out ${fixture}/out)
  set_tests_properties(cli_eval_two_runs PROPERTIES FIXTURES_REQUIRED eval_cli
    PASS_REGULAR_EXPRESSION "\\| Chamfer distance \\(mm\\) +\\| +0\\.0[0-9]+ \\| +0\\.[45][0-9]+ \\|")
  add_test(NAME cli_eval_icp
    COMMAND perseus eval --map ${fixture}/offset/map.ply --align icp:${fixture}/offset/registration.yaml
            --ct ${fixture}/ct_surface.ply)
  set_tests_properties(cli_eval_icp PROPERTIES FIXTURES_REQUIRED eval_cli
    PASS_REGULAR_EXPRESSION "\\| Median distance \\(mm\\) +\\| +0\\.[0-9]+ \\|")
  add_test(NAME cli_eval_corrupt_ply_fails
    COMMAND perseus eval --map ${fixture}/corrupt.ply --ct ${fixture}/ct_surface.ply --align none)
  set_tests_properties(cli_eval_corrupt_ply_fails PROPERTIES FIXTURES_REQUIRED eval_cli
    PASS_REGULAR_EXPRESSION "perseus: error: .*corrupt.ply")
endif()

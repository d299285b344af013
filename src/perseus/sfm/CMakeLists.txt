# Structure from motion through COLMAP (layer 7, beside eval): an external `colmap` binary run as
# subprocesses, its text model converted into the outputs of a run (issue 9).
perseus_module(NAME sfm
  SRCS subprocess.cc colmap_model.cc sfm.cc
  DEPS perseus::eval perseus::registration perseus::mapping perseus::models perseus::io
       perseus::camera perseus::geometry
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_imgcodecs)

perseus_test(NAME colmap_model SRCS colmap_model_test.cc subprocess_test.cc DEPS perseus::sfm)
# On a short simulated sequence with the real `colmap` (a test-only dependency on sim).
perseus_test(NAME sfm SRCS sfm_test.cc DEPS perseus::sfm perseus::sim perseus::eval TIMEOUT 300)

# CLI: a missing COLMAP is one clear line (the perseus target is defined later, in apps/).
if(PERSEUS_BUILD_TESTS)
  add_test(NAME cli_sfm_missing_colmap_fails
    COMMAND perseus sfm --input /nonexistent --camera /nonexistent/camera.yaml
            --out ${CMAKE_CURRENT_BINARY_DIR}/cli_sfm_out --colmap /nonexistent/colmap)
  set_tests_properties(cli_sfm_missing_colmap_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "perseus: error: sfm: COLMAP not found.*apt-get install colmap")
endif()

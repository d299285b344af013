configure_file(${PROJECT_SOURCE_DIR}/cmake/version.h.in ${PROJECT_BINARY_DIR}/src/perseus/version.h)

# Every subcommand lives in its own <name>_command.cc.
file(GLOB PERSEUS_COMMAND_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_command.cc)
add_executable(perseus main.cc ${PERSEUS_COMMAND_SRCS})
target_compile_definitions(perseus PRIVATE
  PERSEUS_DEFAULT_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
target_include_directories(perseus PRIVATE ${PROJECT_BINARY_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
get_property(PERSEUS_MODULE_TARGETS GLOBAL PROPERTY PERSEUS_MODULE_TARGETS)
target_link_libraries(perseus PRIVATE ${PERSEUS_MODULE_TARGETS} CLI11::CLI11)

if(PERSEUS_BUILD_TESTS)
  add_test(NAME cli_help COMMAND perseus --help)
  add_test(NAME cli_version COMMAND perseus --version)
  set_tests_properties(cli_version PROPERTIES PASS_REGULAR_EXPRESSION "perseus ${PROJECT_VERSION}")
  add_test(NAME cli_unknown_option_fails COMMAND perseus --no-such-option)
  set_tests_properties(cli_unknown_option_fails PROPERTIES WILL_FAIL TRUE)
  add_test(NAME cli_bad_camera_file_fails COMMAND perseus camera info /nonexistent/camera.yaml)
  set_tests_properties(cli_bad_camera_file_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "error: camera calibration: /nonexistent/camera.yaml does not exist")
  add_test(NAME cli_demo_submerged_cao_fails
    COMMAND perseus demo --phantom cao --submerged --out ${CMAKE_CURRENT_BINARY_DIR}/demo_sub_cao)
  set_tests_properties(cli_demo_submerged_cao_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "error: demo: --submerged goes with --phantom bph")
  add_test(NAME cli_config_prints_every_section COMMAND perseus config)
  set_tests_properties(cli_config_prints_every_section PROPERTIES
    PASS_REGULAR_EXPRESSION "\nrun:\n.*\npreprocess:\n.*\nslam:\n.*\nmap:\n.*\nregistration:\n")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bad_config.yaml "slam: {windw: 3}\n")
  add_test(NAME cli_config_bad_key_fails
    COMMAND perseus config --config ${CMAKE_CURRENT_BINARY_DIR}/bad_config.yaml)
  set_tests_properties(cli_config_bad_key_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "bad_config.yaml: unknown key 'slam.windw'")
  # Values out of range on the command line are refused before anything runs, naming the flag
  # (they used to be ignored, --window -3, or reported as "invalid SLAM options").
  set(PERSEUS_RUN_REQUIRED --input x --camera x --out ${CMAKE_CURRENT_BINARY_DIR}/never)
  foreach(bad "window;-3;--window: Value -3 not in range 3 to 1000"
              "window;2;--window: Value 2 not in range 3"
              "size;100;--size: 100 is not a multiple of 8" "size;-8;--size: -8 is not > 0"
              "photometric;-0.5;--photometric: -0.5 is not >= 0" "every;0;--every: 0 is not > 0"
              "every;two;--every: two is not a number" "max-frames;-2;--max-frames: -2 is not >= -1"
              "prior-holes;1;--prior-holes: 1 is not in")
    list(GET bad 0 flag)
    list(GET bad 1 value)
    list(GET bad 2 expected)
    add_test(NAME cli_run_bad_${flag}_${value}_fails
      COMMAND perseus run ${PERSEUS_RUN_REQUIRED} --${flag} ${value})
    set_tests_properties(cli_run_bad_${flag}_${value}_fails PROPERTIES
      PASS_REGULAR_EXPRESSION "${expected}")
  endforeach()
  # The same for the other subcommands (the required inputs need only exist: the check comes first).
  set(PERSEUS_ANY_FILE ${PROJECT_SOURCE_DIR}/README.md)
  add_test(NAME cli_infer_bad_every_fails
    COMMAND perseus infer --model x --input x --out ${CMAKE_CURRENT_BINARY_DIR}/never --every 0)
  set_tests_properties(cli_infer_bad_every_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "--every: 0 is not > 0")
  add_test(NAME cli_calibrate_bad_square_fails
    COMMAND perseus calibrate --images x -o ${CMAKE_CURRENT_BINARY_DIR}/never.yaml --square -1)
  set_tests_properties(cli_calibrate_bad_square_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "--square: -1 is not > 0")
  add_test(NAME cli_handeye_bad_max_gap_fails
    COMMAND perseus handeye --robot x --poses x -o ${CMAKE_CURRENT_BINARY_DIR}/never.yaml
            --max-gap 0)
  set_tests_properties(cli_handeye_bad_max_gap_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "--max-gap: 0 is not > 0")
  add_test(NAME cli_eval_bad_coverage_threshold_fails
    COMMAND perseus eval --map ${PERSEUS_ANY_FILE} --ct ${PERSEUS_ANY_FILE}
            --out ${CMAKE_CURRENT_BINARY_DIR}/never --coverage-threshold 0)
  set_tests_properties(cli_eval_bad_coverage_threshold_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "--coverage-threshold: 0 is not > 0")
  add_test(NAME cli_view_bad_max_points_fails
    COMMAND perseus view ${PERSEUS_ANY_FILE} --out ${CMAKE_CURRENT_BINARY_DIR}/never.html
            --max-points 10)
  set_tests_properties(cli_view_bad_max_points_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "--max-points: 10 is not >= 1000")
  add_test(NAME cli_view_not_a_ply_fails
    COMMAND perseus view ${PERSEUS_ANY_FILE} --out ${CMAKE_CURRENT_BINARY_DIR}/never.html)
  set_tests_properties(cli_view_not_a_ply_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "README.md: not a PLY file")
  add_test(NAME cli_simulate_bad_speed_fails
    COMMAND perseus simulate --out ${CMAKE_CURRENT_BINARY_DIR}/never --speed 60)
  set_tests_properties(cli_simulate_bad_speed_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "--speed: 60 is not < 50")
  add_test(NAME cli_undistort_bad_balance_fails
    COMMAND perseus undistort --input x --camera x --out ${CMAKE_CURRENT_BINARY_DIR}/never
            --balance 2)
  set_tests_properties(cli_undistort_bad_balance_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "--balance: 2 is not <= 1")
  add_test(NAME cli_sfm_bad_min_registered_fails
    COMMAND perseus sfm --input x --camera x --out ${CMAKE_CURRENT_BINARY_DIR}/never
            --min-registered -0.5)
  set_tests_properties(cli_sfm_bad_min_registered_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "--min-registered: -0.5 is not >= 0")
endif()

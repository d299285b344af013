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
endif()

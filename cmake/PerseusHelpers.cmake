# One-line helpers for modules, tests and benchmarks.
#
#   perseus_module(NAME util SRCS check.cc logging.cc DEPS spdlog::spdlog)
#       -> library perseus_util (alias perseus::util); DEPS are PUBLIC and must be modules of a
#          lower layer (DESIGN §2) or third-party targets. PRIVATE_DEPS stay inside the module.
#   perseus_test(NAME se3 SRCS se3_test.cc DEPS perseus::geometry)
#       -> test executable perseus_test_<module>_se3, linked with GoogleTest and the PERSEUS test
#          main (per-test seeds), registered with CTest.
#   perseus_benchmark(SRCS se3_benchmark.cc DEPS perseus::geometry)
#       -> sources added to the single `perseus_benchmarks` executable.

function(perseus_module)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;DEPS;PRIVATE_DEPS" ${ARGN})
  set(target perseus_${ARG_NAME})
  add_library(${target} ${ARG_SRCS})
  add_library(perseus::${ARG_NAME} ALIAS ${target})
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_BINARY_DIR}/src)
  target_link_libraries(${target} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  set_property(GLOBAL APPEND PROPERTY PERSEUS_MODULE_TARGETS perseus::${ARG_NAME})
endfunction()

function(perseus_test)
  if(NOT PERSEUS_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "NAME;TIMEOUT" "SRCS;DEPS" ${ARGN})
  get_filename_component(module ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  set(target perseus_test_${module}_${ARG_NAME})
  add_executable(${target} ${ARG_SRCS})
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} perseus_test_main GTest::gtest GTest::gmock)
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  gtest_discover_tests(${target}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    PROPERTIES TIMEOUT ${ARG_TIMEOUT} ENVIRONMENT "PERSEUS_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    DISCOVERY_TIMEOUT 60)
endfunction()

function(perseus_benchmark)
  if(NOT PERSEUS_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SRCS;DEPS" ${ARGN})
  foreach(src ${ARG_SRCS})
    get_filename_component(abs ${src} ABSOLUTE)
    set_property(GLOBAL APPEND PROPERTY PERSEUS_BENCHMARK_SRCS ${abs})
  endforeach()
  set_property(GLOBAL APPEND PROPERTY PERSEUS_BENCHMARK_DEPS ${ARG_DEPS})
endfunction()

# Called once at the end of the top-level CMakeLists.
function(perseus_finalize_benchmarks)
  if(NOT PERSEUS_BUILD_BENCHMARKS)
    return()
  endif()
  get_property(srcs GLOBAL PROPERTY PERSEUS_BENCHMARK_SRCS)
  get_property(deps GLOBAL PROPERTY PERSEUS_BENCHMARK_DEPS)
  if(NOT srcs)
    return()
  endif()
  list(REMOVE_DUPLICATES deps)
  add_executable(perseus_benchmarks ${srcs})
  target_link_libraries(perseus_benchmarks PRIVATE ${deps} benchmark::benchmark_main)
endfunction()

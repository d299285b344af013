cmake_minimum_required(VERSION 3.22)
project(PERSEUS VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PERSEUS_BUILD_TESTS "Build the unit tests" ON)
option(PERSEUS_BUILD_BENCHMARKS "Build the Google Benchmark micro-benchmarks" ON)
set(PERSEUS_WITH_TORCH "AUTO" CACHE STRING "TorchScript backend: ON, OFF or AUTO (if found)")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(PerseusHelpers)
include(PerseusDependencies)

add_compile_options(-Wall -Wextra)

if(PERSEUS_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(src/perseus)
add_subdirectory(apps/perseus)
perseus_finalize_benchmarks()

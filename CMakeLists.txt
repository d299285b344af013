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

# Code for the CPU that builds it: PERSEUS is built from source where it runs, and its dense BA
# (Eigen's fixed-size kernels) is faster with AVX2 and FMA than with x86-64's baseline SSE2: 5-11%
# more frames a second end to end (slam/README.md, "Built for the CPU it runs on"). AVX-512 is
# left out: it was no faster, and GCC 12 warns falsely inside Eigen's AVX-512 kernels. GCC 12
# also flags Eigen's AVX packet access to small fixed-size vectors as partly out of bounds, a
# known false positive (GCC bug 106247, Eigen issue 2506), hence -Wno-array-bounds with GCC.
# OFF: a binary that runs on any CPU of the architecture.
option(PERSEUS_NATIVE "Optimise for the building machine's CPU (-march=native, without AVX-512)" ON)
if(PERSEUS_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native PERSEUS_HAVE_MARCH_NATIVE)
  check_cxx_compiler_flag(-mno-avx512f PERSEUS_HAVE_MNO_AVX512F)
  if(PERSEUS_HAVE_MARCH_NATIVE)
    add_compile_options(-march=native)
    if(PERSEUS_HAVE_MNO_AVX512F)
      add_compile_options(-mno-avx512f)
    endif()
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      add_compile_options(-Wno-array-bounds)
    endif()
  endif()
endif()

if(PERSEUS_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(src/perseus)
add_subdirectory(apps/perseus)
perseus_finalize_benchmarks()

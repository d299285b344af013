# Every third-party library PERSEUS uses, all from Debian's archive
# (scripts/install_deps.sh installs them).

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d videoio video features2d
             optflow dnn ccalib)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(CLI11 QUIET CONFIG)
# cpp-httplib (the live view's server): Debian builds it as a library with a pkg-config file,
# whose flags (OpenSSL, zlib, Brotli support) must match the header's declarations.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPPHTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

# nanoflann is header-only; Debian ships no CMake config for 1.4.
find_path(NANOFLANN_INCLUDE_DIR nanoflann.hpp REQUIRED)
add_library(perseus_nanoflann INTERFACE)
target_include_directories(perseus_nanoflann SYSTEM INTERFACE ${NANOFLANN_INCLUDE_DIR})

if(NOT TARGET CLI11::CLI11)
  find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)
  add_library(CLI11::CLI11 INTERFACE IMPORTED)
  target_include_directories(CLI11::CLI11 INTERFACE ${CLI11_INCLUDE_DIR})
endif()

# Open3D is heavy: only the few .cc files that need it include it (DESIGN §2).
find_package(Open3D QUIET)
if(Open3D_FOUND)
  message(STATUS "PERSEUS: Open3D ${Open3D_VERSION} found")
endif()

# LibTorch (TorchScript backend), optional.
set(PERSEUS_HAVE_TORCH OFF)
if(NOT PERSEUS_WITH_TORCH STREQUAL "OFF")
  find_package(Torch QUIET)
  if(Torch_FOUND)
    set(PERSEUS_HAVE_TORCH ON)
    message(STATUS "PERSEUS: LibTorch found, TorchScript backend enabled")
  elseif(PERSEUS_WITH_TORCH STREQUAL "ON")
    message(FATAL_ERROR "PERSEUS_WITH_TORCH=ON but LibTorch was not found (apt-get install libtorch-dev)")
  else()
    message(STATUS "PERSEUS: LibTorch not found, TorchScript backend disabled")
  endif()
endif()

if(PERSEUS_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(PERSEUS_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

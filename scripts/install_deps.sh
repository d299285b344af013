#!/usr/bin/env bash
# Installs the Debian packages PERSEUS needs, and only those that are missing.
#
#   scripts/install_deps.sh [core|all]     (default: all)
#
#   core  compiler, CMake and the C++ libraries the library and its tests link against
#   all   core + LibTorch (TorchScript runtime), Python/PyTorch/ONNX (demo-model training)
#         and COLMAP (structure-from-motion baseline)
#
# Idempotent: packages already installed are skipped, so a second run costs a second. Works as
# root or through sudo, and waits for another apt/dpkg run to release its lock.
set -euo pipefail

group="${1:-all}"

core=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev                # geometry, BA
  libopencv-dev libopencv-contrib-dev   # images, calibration, DIS flow, DNN (ONNX), video
  libopen3d-dev                # ICP, point-cloud utilities
  libembree-dev libtbb-dev     # ray casting for the simulator, parallel loops
  libnanoflann-dev             # k-d trees for closest-point metrics
  libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev libyaml-cpp-dev
  libjs-three                  # three.js: the map in 3D in the browser (map.html)
  libcpp-httplib-dev           # the live view's HTTP server (run --live-view)
  libgtest-dev libgmock-dev libbenchmark-dev
  ffmpeg                       # video encoding/decoding through OpenCV
)
extra=(
  libtorch-dev                 # TorchScript runtime (optional backend)
  python3-torch python3-onnx python3-numpy python3-opencv  # training and exporting the demo models
  colmap                       # SfM baseline
)

case "$group" in
  core) wanted=("${core[@]}") ;;
  all) wanted=("${core[@]}" "${extra[@]}") ;;
  *) echo "install_deps.sh: unknown group '$group' (expected core or all)" >&2; exit 2 ;;
esac

missing=()
for pkg in "${wanted[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$pkg")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#wanted[@]} packages present"
  exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
  sudo_cmd=()
elif command -v sudo >/dev/null 2>&1; then
  sudo_cmd=(sudo)
else
  echo "install_deps: need root or sudo to install: ${missing[*]}" >&2
  exit 1
fi

# Wait (up to 10 minutes) for another package manager to finish.
apt_opts=(-o DPkg::Lock::Timeout=600 -y -q --no-install-recommends)
echo "install_deps: installing ${#missing[@]} package(s): ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get -o DPkg::Lock::Timeout=600 update -q >/dev/null
"${sudo_cmd[@]}" apt-get install "${apt_opts[@]}" "${missing[@]}"

#!/usr/bin/env bash
# The README's test command: installs what is missing, builds, and runs every test with CTest.
# Exits non-zero if anything fails.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
scripts/install_deps.sh all
scripts/build.sh
built=$(date +%s)
echo "build: $((built - start)) s"
cd build
ctest --output-on-failure -j "${PERSEUS_JOBS:-$(nproc)}" --timeout 900
echo "tests: $(($(date +%s) - built)) s"

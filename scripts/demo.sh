#!/usr/bin/env bash
# The README's main command: installs what is missing, builds, and runs the most complete job
# PERSEUS can do on its built-in default, writing to ./out/demo (or $1).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh all
scripts/build.sh
out="${1:-out/demo}"
if build/apps/perseus/perseus demo --help >/dev/null 2>&1; then
  exec build/apps/perseus/perseus demo --out "$out"
fi
# Until the full pipeline exists: render a phantom with complete ground truth.
build/apps/perseus/perseus simulate --phantom cao --frames 90 --out "$out"
build/apps/perseus/perseus camera info "$out/camera.yaml"

#!/bin/bash
# SLAM benchmark on simulated phantoms (issue 5): renders the sequences (fixed seeds) with
# `perseus simulate`, runs `perseus run` in RGB mode, in RGB-D mode with a corrupted prior
# (ground-truth depth with 5% smooth noise and a 3% scale error: `rgbd`) and with the exact
# ground truth (`rgbd_exact`), and prints one line per sequence and mode with the ATE
# (evaluate_trajectory.py) and the run's own figures (fps, global BA, keyframe depth error).
# A folder of depth maps is a measured prior (`perseus run --depth-kind`). MODES picks the modes
# (default "rgb rgbd rgbd_exact"; `rgbd_holes` is the corrupted prior with 30% of it missing in
# blobs, as a depth sensor drops out).
#
# usage: run_benchmark.sh PERSEUS_BINARY WORK_DIR [FRAMES] [DIFFICULTY] [TAG [RUN OPTIONS...]]
#   TAG names a variant (its output folders end in _TAG); the options after it go to every
#   `perseus run`, e.g. `... 600 real photo --photometric 0.01` for the photometric study.
set -euo pipefail
BIN=$1
WORK=$2
FRAMES=${3:-600}
DIFF=${4:-real}
TAG=${5:-}
shift $(($# < 5 ? $# : 5))
VARIANT=("$@")
HERE=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$WORK"
# name phantom seed
SEQUENCES="cao1 cao 11
cao2 cao 12
cao3 cao 13
bph1 bph 21
bph2 bph 22"
echo "$SEQUENCES" | while read -r name phantom seed; do
  data="$WORK/${name}_${DIFF}"
  if [ ! -f "$data/poses_gt.tum" ]; then
    "$BIN" -q simulate --phantom "$phantom" --seed "$seed" --frames "$FRAMES" --difficulty "$DIFF" \
      --size 480x480 --calib-images 0 --out "$data" --overwrite
  fi
  for mode in ${MODES:-rgb rgbd rgbd_exact}; do
    out="$WORK/${name}_${DIFF}_${mode}${TAG:+_$TAG}"
    extra=(--mode rgb)
    case "$mode" in
      rgbd) extra=(--mode rgbd --depth "$data/depth" --prior-noise 0.05 --prior-scale 1.03) ;;
      rgbd_exact) extra=(--mode rgbd --depth "$data/depth") ;;
      rgbd_holes) extra=(--mode rgbd --depth "$data/depth" --prior-noise 0.05 --prior-scale 1.03
                         --prior-holes 0.3) ;;
    esac
    /usr/bin/time -f "peak_rss_kb %M" "$BIN" -q run --input "$data" --camera "$data/camera.yaml" \
      "${extra[@]}" "${VARIANT[@]}" --eval-depth "$data/depth" --out "$out" > "$out.log" 2>&1 || true
    ate=$(/usr/bin/python3 "$HERE/evaluate_trajectory.py" "$out/trajectory.tum" "$data/poses_gt.tum" 2>/dev/null || echo '{}')
    echo "$name $DIFF $mode${TAG:+ $TAG} $ate"
    grep -E "frames|keyframe|global BA|global scale|track \(per|peak_rss" "$out.log" | sed 's/^/    /'
  done
done

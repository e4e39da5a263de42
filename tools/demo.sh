#!/usr/bin/env bash
# The README's main command: SLAM on the embedded default sequence, scored against its ground truth.
#
# 1. generate (once, then reuse from .cache/) the default sequence: the simulator's `dynamic`
#    scenario, 300 frames of 640x480 RGB-D at 30 Hz, people walking through the view;
# 2. run stillpoint-slam on it (sequential mode: the same result every time);
# 3. score the trajectory with `stillpoint eval`: the APE/RPE table, metrics.json and plots.
# Outputs go to out/demo/ (override with the first argument).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${1:-$ROOT/out/demo}"
"$ROOT/tools/setup.sh" > "$ROOT/build.setup.log" 2>&1 || { cat "$ROOT/build.setup.log"; exit 1; }
SEQUENCE="$ROOT/.cache/default_dynamic_tum_300"
"$ROOT/.venv/bin/stillpoint" sim --scenario dynamic --camera tum --frames 300 --out "$SEQUENCE" --reuse > /dev/null
echo "sequence: $SEQUENCE (simulated, dynamic scenario, 300 frames)"
"$ROOT/build/bin/stillpoint-slam" --config "$SEQUENCE/camera.yaml" --dataset "$SEQUENCE" --out "$OUT/slam" --sequential
echo
"$ROOT/.venv/bin/stillpoint" eval "$SEQUENCE/groundtruth.txt" "$OUT/slam/CameraTrajectory.txt" \
  --frames "$SEQUENCE" --name default_dynamic --label stillpoint --out "$OUT/eval"

#!/usr/bin/env bash
# The README's main command: SLAM with dynamic-object masking on the embedded default sequence,
# scored against its ground truth and against the same run without masking.
#
# 1. generate (once, then reuse from .cache/) the default sequence: the simulator's `dynamic`
#    scenario, 300 frames of 640x480 RGB-D at 30 Hz, people walking through the view;
# 2. run stillpoint-slam on it twice (sequential mode: the same result every time): without
#    masking, and with masking: YOLO11n-seg through OpenCV DNN when ../shared/models has the model
#    (configs/sim_tum_rgbd.yaml), else the simulator's ground-truth people masks (said so);
# 3. score both with `stillpoint eval` (APE/RPE tables, metrics.json, plots) and compare them.
# Outputs go to out/demo/ (override with the first argument).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${1:-$ROOT/out/demo}"
"$ROOT/tools/setup.sh" > "$ROOT/build.setup.log" 2>&1 || { cat "$ROOT/build.setup.log"; exit 1; }
SEQUENCE="$ROOT/.cache/default_dynamic_tum_300"
SLAM="$ROOT/build/bin/stillpoint-slam"
TOOLS="$ROOT/.venv/bin/stillpoint"
CONFIG="$ROOT/configs/sim_tum_rgbd.yaml"
MODEL="$ROOT/../shared/models/yolo11n-seg-320-dq.onnx"
"$TOOLS" sim --scenario dynamic --camera tum --frames 300 --out "$SEQUENCE" --reuse > /dev/null
echo "sequence: $SEQUENCE (simulated, dynamic scenario, 300 frames)"

if [[ -f "$MODEL" ]]; then
  MASKING=()  # the config masks with YOLO by default
  LABEL="masked (YOLO11n-seg 320, sync)"
else
  MASKING=(--set dynamic.enabled=true --set dynamic.source=folder --set "dynamic.mask_folder=$SEQUENCE/mask")
  LABEL="masked (simulator ground-truth masks: $MODEL not found)"
fi
echo "run 1: unmasked"
"$SLAM" --config "$CONFIG" --dataset "$SEQUENCE" --out "$OUT/unmasked" --sequential --set dynamic.enabled=false
echo "run 2: $LABEL"
"$SLAM" --config "$CONFIG" --dataset "$SEQUENCE" --out "$OUT/slam" --sequential --save-masks --save-features \
  "${MASKING[@]}"
echo
"$TOOLS" eval "$SEQUENCE/groundtruth.txt" "$OUT/unmasked/CameraTrajectory.txt" \
  --frames "$SEQUENCE" --name default_dynamic --label unmasked --out "$OUT/eval_unmasked" > /dev/null
"$TOOLS" eval "$SEQUENCE/groundtruth.txt" "$OUT/slam/CameraTrajectory.txt" \
  --frames "$SEQUENCE" --name default_dynamic --label masked --out "$OUT/eval"
echo
"$TOOLS" compare "$OUT/eval_unmasked" "$OUT/eval" --baseline "$OUT/eval_unmasked"

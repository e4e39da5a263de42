#!/usr/bin/env bash
# The "Mask propagation (async)" table of docs/BENCHMARKS.md: masks from a segmentation L frames
# old carried to each frame by each dynamic.propagation (dense, sparse, none), scored against the
# frame's exact masks (simulated dynamic RGB-D, the simulator's masks, lag 8) and against the
# frame's own sync YOLO mask (Bonn, YOLO 320, lag 4), no dilation; with each run's ATE and the
# median time to carry a mask. Deterministic (--sequential).
#   tools/propagation_table.sh OUT_DIR
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
usage() { sed -n '2,7p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
if [ $# -ge 1 ] && { [ "$1" = "-h" ] || [ "$1" = "--help" ]; }; then usage; exit 0; fi
if [ $# -ne 1 ]; then usage >&2; exit 2; fi
OUT=$1
SLAM=build/bin/stillpoint-slam
TOOLS=.venv/bin/stillpoint
SIM=out/bench/seq/sim_dynamic_tum_300
BONN=../shared/datasets/bonn_crowd_busy100
for ds in $SIM $BONN; do [ -d "$ds" ] || { echo "propagation_table: $ds not found" >&2; exit 2; }; done
mkdir -p "$OUT"
slam() {  # out config dataset extra...
  local out=$1 config=$2 dataset=$3
  shift 3
  [ -f "$out/run.json" ] && return 0
  "$SLAM" --config "$config" --dataset "$dataset" --out "$out" --sequential --save-masks \
    --set dynamic.enabled=true --set dynamic.dilation_px=0 "$@" > "$out.log" 2>&1 ||
    { echo "propagation_table: $out failed, see $out.log" >&2; exit 1; }
}
slam "$OUT/bonn_sync" configs/bonn.yaml $BONN  # the reference masks: each frame's own segmentation
for P in dense sparse none; do
  slam "$OUT/sim_$P" configs/sim_tum_rgbd.yaml $SIM --set dynamic.source=folder \
    --set "dynamic.mask_folder=$PWD/$SIM/mask" --set dynamic.policy=async \
    --set dynamic.sequential_lag_frames=8 --set dynamic.propagation=$P
  slam "$OUT/bonn_$P" configs/bonn.yaml $BONN --set dynamic.policy=async \
    --set dynamic.sequential_lag_frames=4 --set dynamic.propagation=$P
done
row() {  # truth_masks run dataset [eval options...]
  local truth=$1 run=$2 dataset=$3
  shift 3
  local scores ate carry
  scores=$("$TOOLS" masks score "$truth" "$run/masks" --json)
  ate=$("$TOOLS" eval "$dataset/groundtruth.txt" "$run/CameraTrajectory.txt" --frames "$dataset" "$@" --no-plots |
    awk '$1 == "ape_trans" {print $3}')
  carry=$(python3 -c "import json, statistics, sys; f = json.load(open(sys.argv[1]))['frames']; print(round(statistics.median(x['times_ms']['mask'] - x['times_ms']['segment'] for x in f), 1))" "$run/run.json")
  python3 -c "import json, sys; s = json.loads(sys.argv[1]); print(f\"{s['recall_median']:.3f} / {s['recall_p10']:.2f} | {s['iou_median']:.2f} | {float(sys.argv[2]):.4f} m | {sys.argv[3]} ms\")" "$scores" "$ate" "$carry"
}
echo "| propagation | sim, GT masks, lag 8: recall median / p10 | IoU median | ATE | mask time | Bonn, YOLO 320, lag 4: recall median / p10 | IoU | ATE | mask time |"
echo "|---|---|---|---|---|---|---|---|---|"
for P in dense sparse none; do
  echo "| $P | $(row $SIM/mask "$OUT/sim_$P" $SIM) | $(row "$OUT/bonn_sync/masks" "$OUT/bonn_$P" $BONN) |"
done

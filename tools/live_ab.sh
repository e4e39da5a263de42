#!/usr/bin/env bash
# Live speed of two builds side by side: paced runs (--realtime, threaded, masking off) of the
# fr1/rpy and Bonn excerpts (3 repeats) and the 3000-frame simulated route (2 repeats), the two
# binaries alternating run by run, one run at a time, so that the machine's drift over the
# session hits both alike. Then the per-frame and per-keyframe figures of each, pooled over its
# runs (median / p90 / p99 ms). docs/BENCHMARKS.md, "Live speed".
#   tools/live_ab.sh OLD_BINARY NEW_BINARY OUT_DIR
# OLD_BINARY: e.g. a build of an earlier commit (git worktree add /tmp/old COMMIT; cmake -S
# /tmp/old -B /tmp/old/build -G Ninja -DCMAKE_BUILD_TYPE=Release; cmake --build /tmp/old/build
# --target stillpoint-slam). The 3000-frame route must be in out/bench/seq/sim_ideal_3000
# (.venv/bin/stillpoint sim --scenario ideal --frames 3000 --out out/bench/seq/sim_ideal_3000).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
usage() { sed -n '2,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
if [ $# -ge 1 ] && { [ "$1" = "-h" ] || [ "$1" = "--help" ]; }; then usage; exit 0; fi
if [ $# -ne 3 ]; then usage >&2; exit 2; fi
OLD=$1 NEW=$2 OUT=$3
for bin in "$OLD" "$NEW"; do
  [ -x "$bin" ] || { echo "live_ab: $bin is not an executable stillpoint-slam" >&2; exit 2; }
done
S=../shared/datasets
for ds in $S/tum_fr1_rpy_first100 $S/bonn_crowd_busy100 out/bench/seq/sim_ideal_3000; do
  [ -d "$ds" ] || { echo "live_ab: sequence $ds not found" >&2; exit 2; }
done
mkdir -p "$OUT"
run() {  # binary label sequence config dataset rep
  local out="$OUT/$3_$2_$6"
  [ -f "$out/run.json" ] && return 0  # finished before: an interrupted comparison goes on
  "$1" --config "$4" --dataset "$5" --out "$out" --realtime --set dynamic.enabled=false > "$out.log" 2>&1 ||
    { echo "live_ab: $out failed, see $out.log" >&2; exit 1; }
}
for rep in 1 2 3; do
  for label in old new; do
    bin=$OLD; [ $label = new ] && bin=$NEW
    run "$bin" $label fr1 configs/tum_fr1.yaml $S/tum_fr1_rpy_first100 $rep
    run "$bin" $label bonn configs/bonn.yaml $S/bonn_crowd_busy100 $rep
    if [ $rep -le 2 ]; then run "$bin" $label sim3000 configs/sim_rgbd.yaml out/bench/seq/sim_ideal_3000 $rep; fi
  done
done
python3 - "$OUT" <<'PY'
import collections, glob, json, statistics, sys

def quantile(xs, p):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(p * len(xs)))]

pool = collections.defaultdict(lambda: collections.defaultdict(list))
for path in sorted(glob.glob(sys.argv[1] + "/*_*_*/run.json")):
    sequence, label, _ = path.split("/")[-2].rsplit("_", 2)
    run = json.load(open(path))
    cell = pool[(sequence, label)]
    for frame in run["frames"][1:]:
        for stage in ("extract", "track", "track_local_map", "track_optimise", "lock_wait", "total"):
            cell[stage].append(frame["times_ms"][stage])
        cell["local map keyframes"].append(frame["local_map"]["keyframes"])
    for keyframe in run["keyframes"]:
        exclusive = keyframe["locks"]["exclusive"]
        cell["mapping: exclusive, per keyframe"].append(exclusive["hold_ms"])
        if "longest_hold_ms" in exclusive:
            cell["mapping: longest exclusive section"].append(exclusive["longest_hold_ms"])
for (sequence, label), cell in sorted(pool.items()):
    print(f"{sequence} {label}")
    for name, xs in cell.items():
        print(f"  {name:36s} {statistics.median(xs):8.2f} {quantile(xs, 0.9):8.2f} {quantile(xs, 0.99):8.2f}")
PY

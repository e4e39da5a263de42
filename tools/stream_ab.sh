#!/usr/bin/env bash
# Does streaming to a viewer slow tracking? Paced, threaded runs (--realtime) of the Bonn excerpt
# with live masking (async, the live policy) and of fr1/rpy unmasked, each three ways, alternating
# run by run (3 repeats): no --stream; --stream to `stillpoint view --live` (a viewer that keeps
# up, saving an .rrd); --stream to a socket that is bound but never read (a stalled viewer: its
# queue fills, then every record is dropped). Prints per way the pooled per-frame tracking time
# (times_ms.track) and frame time (times_ms.total), median / p90 / p99 ms, and the records sent and
# dropped. docs/BENCHMARKS.md, "Live viewer stream".
#   tools/stream_ab.sh OUT_DIR
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
usage() { sed -n '2,9p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
if [ $# -ge 1 ] && { [ "$1" = "-h" ] || [ "$1" = "--help" ]; }; then usage; exit 0; fi
if [ $# -ne 1 ]; then usage >&2; exit 2; fi
OUT=$1
SLAM=build/bin/stillpoint-slam
TOOLS=.venv/bin/stillpoint
S=../shared/datasets
for ds in $S/tum_fr1_rpy_first100 $S/bonn_crowd_busy100; do
  [ -d "$ds" ] || { echo "stream_ab: sequence $ds not found" >&2; exit 2; }
done
mkdir -p "$OUT"
SOCKET="$OUT/live.sock"
slam() {  # out config dataset extra...
  local out=$1 config=$2 dataset=$3
  shift 3
  [ -f "$out/run.json" ] && return 0  # finished before: an interrupted comparison goes on
  "$SLAM" --config "$config" --dataset "$dataset" --out "$out" --realtime "$@" > "$out.log" 2>&1 ||
    { echo "stream_ab: $out failed, see $out.log" >&2; exit 1; }
}
run() {  # way sequence config dataset rep extra...
  local way=$1 sequence=$2 config=$3 dataset=$4 rep=$5
  shift 5
  local out="$OUT/${sequence}_${way}_$rep" helper=""
  case $way in
    none) slam "$out" "$config" "$dataset" "$@"; return ;;
    viewer)
      "$TOOLS" view --live "$SOCKET" --save "$out.rrd" > "$out.viewer.log" 2>&1 &
      helper=$! ;;
    stalled)
      python3 -c "import signal, socket, sys; s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM); s.bind(sys.argv[1]); signal.pause()" "$SOCKET" &
      helper=$! ;;
  esac
  until [ -S "$SOCKET" ]; do sleep 0.1; done  # the receiver has bound its socket
  slam "$out" "$config" "$dataset" --stream "$SOCKET" "$@"
  if [ $way = viewer ]; then wait "$helper"; else kill "$helper"; wait "$helper" 2>/dev/null || true; fi
  rm -f "$SOCKET"
}
for rep in 1 2 3; do
  for way in none viewer stalled; do
    run $way bonn configs/bonn.yaml $S/bonn_crowd_busy100 $rep --set dynamic.policy=async
    run $way fr1 configs/tum_fr1.yaml $S/tum_fr1_rpy_first100 $rep --set dynamic.enabled=false
  done
done
python3 - "$OUT" <<'PY'
import collections, glob, json, sys

def quantile(xs, p):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(p * len(xs)))]

pool = collections.defaultdict(lambda: collections.defaultdict(list))
for path in sorted(glob.glob(sys.argv[1] + "/*_*_*/run.json")):
    sequence, way, _ = path.split("/")[-2].rsplit("_", 2)
    run = json.load(open(path))
    entry = pool[(sequence, way)]
    for frame in run["frames"]:
        entry["track"].append(frame["times_ms"]["track"])
        entry["total"].append(frame["times_ms"]["total"])
    stream = run["summary"].get("stream") or {"sent": 0, "dropped": 0}
    entry["sent"].append(stream["sent"])
    entry["dropped"].append(stream["dropped"])
print("| sequence | stream to | tracking median / p90 / p99 ms | frame total median / p90 / p99 ms | records sent / dropped per run |")
print("|---|---|---|---|---|")
for (sequence, way), entry in sorted(pool.items()):
    track = " / ".join(f"{quantile(entry['track'], p):.1f}" for p in (0.5, 0.9, 0.99))
    total = " / ".join(f"{quantile(entry['total'], p):.1f}" for p in (0.5, 0.9, 0.99))
    sent = ", ".join(f"{s}/{d}" for s, d in zip(entry["sent"], entry["dropped"]))
    print(f"| {sequence} | {way} | {track} | {total} | {sent} |")
PY

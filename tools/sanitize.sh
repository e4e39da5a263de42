#!/usr/bin/env bash
# Builds stillpoint-slam with a sanitizer and runs threaded SLAM under it (not part of CI: a TSan
# build runs ~10x slower). Usage: tools/sanitize.sh thread|address [FRAMES] [DATASET]
#   thread:  ThreadSanitizer on a threaded run (reader thread, mapping thread, async segmentation
#            thread with the simulator's exact masks): reports data races between the stages;
#   address: AddressSanitizer (+ leak check) on the same run.
# The build goes to build-<sanitizer>/; the sequence is the simulator's dynamic scenario, or DATASET
# (a generated sequence with its camera.yaml, e.g. a multi-lap route, so loop closing and its
# global-BA thread run beside tracking and local mapping; masks then come from DATASET/mask).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SANITIZER="${1:?usage: tools/sanitize.sh thread|address [FRAMES]}"
FRAMES="${2:-120}"
case "$SANITIZER" in thread | address) ;; *) echo "sanitizer must be thread or address, not '$SANITIZER'" >&2; exit 2 ;; esac
BUILD="$ROOT/build-$SANITIZER"
"$ROOT/tools/setup.sh" > /dev/null
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTILLPOINT_SANITIZE="$SANITIZER" \
  -DSTILLPOINT_BUILD_TESTS=OFF -DSTILLPOINT_BUILD_BENCHMARKS=OFF > "$BUILD.configure.log"
cmake --build "$BUILD" --target stillpoint-slam
SEQUENCE="${3:-}"
if [ -z "$SEQUENCE" ]; then
  SEQUENCE="$ROOT/.cache/sanitize_dynamic_tum_$FRAMES"
  "$ROOT/.venv/bin/stillpoint" sim --scenario dynamic --camera tum --frames "$FRAMES" --out "$SEQUENCE" --reuse > /dev/null
fi
OUT="$ROOT/out/sanitize-$SANITIZER"
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$ROOT/tools/tsan.supp"
export ASAN_OPTIONS="halt_on_error=1 detect_leaks=1"
# --threads 1: OpenCV's parallel loops run through TBB, whose synchronisation TSan cannot see in
# Debian's uninstrumented build (every parallel_for_ would be reported); the OpenMP threads of
# SuiteSparse's CHOLMOD inside Ceres are the same case (tools/tsan.supp). Our own threads (frame
# reader, local mapping, loop closing, global BA, async segmentation) still run side by side.
"$BUILD/bin/stillpoint-slam" --threads 1 --config "$SEQUENCE/camera.yaml" --dataset "$SEQUENCE" --out "$OUT" \
  --set dynamic.enabled=true --set dynamic.source=folder --set "dynamic.mask_folder=$SEQUENCE/mask" \
  --set dynamic.policy=async --max-frames "$FRAMES"
echo "sanitize: $SANITIZER: no report (outputs in $OUT)"

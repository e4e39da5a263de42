#!/usr/bin/env bash
# The README's main command. At this stage of the project (foundation: configs, camera models,
# dataset readers, CLI) it validates a config and every frame of a real sequence with
# `stillpoint-slam --dry-run` and prints the summary. The SLAM run itself replaces this when the
# tracking core lands.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/tools/setup.sh" > "$ROOT/build.setup.log" 2>&1 || { cat "$ROOT/build.setup.log"; exit 1; }
SHARED="${STILLPOINT_SHARED:-$ROOT/../shared}"
DATASET="${1:-$SHARED/datasets/tum_fr1_rpy_first100}"
if [ ! -d "$DATASET" ]; then
  echo "demo: no dataset at $DATASET (pass a TUM RGB-D folder as the first argument)" >&2
  exit 1
fi
exec "$ROOT/build/bin/stillpoint-slam" --config "$ROOT/configs/tum_fr1.yaml" --dataset "$DATASET" --dry-run

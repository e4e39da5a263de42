#!/usr/bin/env bash
# The README's main command: the main job on the embedded default sequence.
#
# The default sequence is generated (once, then reused from .cache/) by the scenario generator:
# the `dynamic` scenario, 640x480 RGB-D, 300 frames at 30 Hz, people walking through the view,
# with exact ground truth. At this stage of the project (tracking and mapping are not built yet)
# the job validates the generated camera config and every frame with `stillpoint-slam --dry-run`;
# the SLAM run and its evaluation replace this when the tracking core lands.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/tools/setup.sh" > "$ROOT/build.setup.log" 2>&1 || { cat "$ROOT/build.setup.log"; exit 1; }
SEQUENCE="$ROOT/.cache/default_dynamic_tum_300"
"$ROOT/.venv/bin/stillpoint" sim --scenario dynamic --camera tum --frames 300 --out "$SEQUENCE" --reuse
echo
exec "$ROOT/build/bin/stillpoint-slam" --config "$SEQUENCE/camera.yaml" --dataset "$SEQUENCE" --dry-run

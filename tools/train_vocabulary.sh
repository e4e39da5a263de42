#!/usr/bin/env bash
# Trains the default place-recognition vocabulary reproducibly: fixed seeds, the inputs listed in
# configs/vocabulary/default_sources.yaml (generated sequences, made here into .cache/vocabulary/,
# and the real excerpts in ../shared/datasets), one command. Same inputs, same file, bit for bit.
# Usage: tools/train_vocabulary.sh [OUT_FILE [extra stillpoint-vocab train options, e.g. --levels 5]]
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${1:-$ROOT/configs/vocabulary/stillpoint_k10L4.spvoc}"
[[ $# -gt 0 ]] && shift
CACHE="$ROOT/.cache/vocabulary"
SIM=("$ROOT/.venv/bin/stillpoint" sim)
mkdir -p "$CACHE"
"${SIM[@]}" --scenario ideal --camera tum --frames 600 --seed 11 --out "$CACHE/ideal_tum_600" --reuse > /dev/null
"${SIM[@]}" --scenario low_light --camera reference --frames 300 --seed 12 --out "$CACHE/low_light_300" --reuse > /dev/null
"${SIM[@]}" --scenario dynamic --camera tum --frames 300 --seed 13 --out "$CACHE/dynamic_tum_300" --reuse > /dev/null
"$ROOT/build/bin/stillpoint-vocab" train --sources "$ROOT/configs/vocabulary/default_sources.yaml" \
  --k 10 --levels 4 --seed 1 --out "$OUT" "$@"

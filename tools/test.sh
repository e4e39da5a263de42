#!/usr/bin/env bash
# Runs every test: setup (tools/setup.sh), C++ lint (tools/lint.sh), ruff, the C++ suites (ctest) and the Python suites
# (pytest). Fails if either runner runs no test.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${STILLPOINT_BUILD_DIR:-$ROOT/build}"
"$ROOT/tools/setup.sh"

"$ROOT/tools/lint.sh"

echo "[test] ruff"
"$ROOT/.venv/bin/ruff" check "$ROOT/tools" "$ROOT/tests/python"

echo "[test] ctest"
(cd "$BUILD_DIR" && ctest --output-on-failure --no-tests=error -j "$(nproc)")

echo "[test] pytest"
# pytest exits 5 when it collects no test, so an empty suite fails here too. The suite runs on
# one worker per core (pytest-xdist; STILLPOINT_TEST_WORKERS overrides, 0: in this process): most
# of its time is single-threaded simulation and SLAM runs: 48 -> 25 min on 2 cores (the whole
# command 57 -> 30 min from a clean clone). The slowest tests are listed at the end.
WORKERS="${STILLPOINT_TEST_WORKERS:-auto}"
(cd "$ROOT" && "$ROOT/.venv/bin/python" -m pytest -n "$WORKERS" --durations=15 "$@")

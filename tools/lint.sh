#!/usr/bin/env bash
# C++ lint: clang-format (every file: the tree is formatted, .clang-format) and clang-tidy
# (.clang-tidy) on the C++ sources changed by the last commit, or on all of them with --all
# (clang-tidy takes ~10-30 s a file here, too slow for every run). Needs build/compile_commands.json
# (tools/setup.sh makes it). Run by tools/test.sh.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${STILLPOINT_BUILD_DIR:-$ROOT/build}"
cd "$ROOT"

echo "[lint] clang-format"
mapfile -t sources < <(git ls-files '*.cpp' '*.h')
clang-format --dry-run -Werror "${sources[@]}"

if [ "${1:-}" = "--all" ]; then
  mapfile -t tidy < <(git ls-files 'libslam/*.cpp' 'app/*.cpp')
else
  mapfile -t tidy < <(git diff-tree --no-commit-id --name-only --diff-filter=AM -r HEAD -- 'libslam/*.cpp' 'app/*.cpp' 2>/dev/null || true)
fi
if [ ${#tidy[@]} -eq 0 ]; then
  echo "[lint] clang-tidy: no C++ source changed by the last commit"
  exit 0
fi
echo "[lint] clang-tidy on ${#tidy[@]} file(s)"
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
if ! clang-tidy -p "$BUILD_DIR" --quiet "${tidy[@]}" > "$log" 2>&1; then
  grep -v "warnings generated" "$log"
  exit 1
fi

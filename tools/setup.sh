#!/usr/bin/env bash
# Stillpoint's one setup script: installs what is missing, nothing more, and is safe to re-run.
#   1. Debian packages for the C++ build (apt-get; through sudo when not root), only those missing;
#   2. the Python virtual environment .venv at the repository root, updated when pyproject.toml changes;
#   3. the C++ build in build/ (configured once, then incremental).
# A second run with nothing changed takes a few seconds. Used by both README commands.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${STILLPOINT_BUILD_DIR:-$ROOT/build}"
VENV="$ROOT/.venv"
JOBS="${STILLPOINT_JOBS:-$(nproc)}"

APT_PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libopencv-dev libeigen3-dev libceres-dev libyaml-cpp-dev libcli11-dev libspdlog-dev
  libgtest-dev libbenchmark-dev nlohmann-json3-dev clang-format clang-tidy
  chromium  # headless: the browser test of `stillpoint report` and its --screenshot
)

say() { printf '[setup] %s\n' "$*"; }

install_apt_packages() {
  local missing=()
  for package in "${APT_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
  done
  # Debian's python3 needs python3-venv for `python3 -m venv`; other Pythons (pyenv) ship it.
  if ! python3 -c "import ensurepip, venv" 2>/dev/null; then missing+=(python3-venv); fi
  if [ ${#missing[@]} -eq 0 ]; then
    say "Debian packages: all present"
    return
  fi
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then sudo=(sudo); fi
  say "installing Debian packages: ${missing[*]}"
  "${sudo[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

setup_venv() {
  local stamp="$VENV/.stillpoint-installed"
  local wanted
  wanted="$(sha256sum "$ROOT/pyproject.toml" | cut -d' ' -f1)"
  if [ -x "$VENV/bin/python" ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$wanted" ]; then
    say "Python environment: up to date ($VENV)"
    return
  fi
  if [ ! -x "$VENV/bin/python" ]; then
    say "creating Python environment $VENV"
    python3 -m venv "$VENV"
  fi
  say "installing Python packages from pyproject.toml into $VENV"
  "$VENV/bin/python" -m pip install --quiet --upgrade pip
  "$VENV/bin/python" -m pip install --quiet -e "$ROOT[dev]"
  echo "$wanted" > "$stamp"
}

build_cpp() {
  if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
    say "configuring the C++ build in $BUILD_DIR"
    cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release > "$BUILD_DIR.configure.log" 2>&1 \
      || { cat "$BUILD_DIR.configure.log"; exit 1; }
  fi
  say "building C++ ($JOBS jobs)"
  cmake --build "$BUILD_DIR" -j "$JOBS"
}

install_apt_packages
setup_venv
build_cpp
say "ready: $BUILD_DIR/bin/stillpoint-slam, $VENV/bin/stillpoint"

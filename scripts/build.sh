#!/usr/bin/env bash
# Sets radray up on Debian 12: installs the packages it needs (scripts/deps.sh), then
# configures and builds Release into build/. Idempotent; ccache makes rebuilds cheap.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
BUILD_DIR="${RADRAY_BUILD_DIR:-build}"
if [ ! -f "$BUILD_DIR/build.ninja" ]; then
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$BUILD_DIR" -j "$(nproc)"

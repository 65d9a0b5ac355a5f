#!/usr/bin/env bash
# Sets up, builds and runs the whole default test suite (ctest). Longer suites carry
# ctest labels and are excluded here; see README.md for their commands.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
BUILD_DIR="${RADRAY_BUILD_DIR:-build}"
cd "$BUILD_DIR"
ctest --output-on-failure -j "$(nproc)" --label-exclude slow "$@"

#!/usr/bin/env bash
# Sets up, builds and renders the default scene (the Bitterli Cornell box) to
# out/cornell.exr (linear, with layers) and out/cornell.png (sRGB).
# Extra arguments go to `radray render` (e.g. --spp 64 --width 1024 --height 1024).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
BUILD_DIR="${RADRAY_BUILD_DIR:-build}"
"$BUILD_DIR/bin/radray" render scenes/cornell-box/scene.xml --method hybrid \
  --width 512 --height 512 --spp 64 \
  -o out/cornell.exr -o out/cornell.png --stats out/cornell.stats.json "$@"

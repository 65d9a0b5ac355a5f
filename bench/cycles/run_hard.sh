#!/usr/bin/env bash
# Hard cases against Blender Cycles (issue 16, "third-party agreement"): for each scene,
# a radray path-traced reference (or the stored one), Cycles at a ladder of sample counts
# against it (run_cycles.sh), and the hybrid at its defaults against Cycles' last image.
# Bench only, never CI; small images.
#
#   bench/cycles/run_hard.sh [--threads 1]
#
# Writes out/bench-hard/<case>/ and prints, per case, Cycles against the reference and
# the hybrid against Cycles (relMSE and mean ratio, bench_image_metrics).
set -euo pipefail
cd "$(dirname "$0")/../.."
THREADS=1
[ "${1:-}" = "--threads" ] && THREADS=$2
BUILD="${RADRAY_BUILD_DIR:-build}"
BIN="$BUILD/bin/radray" METRICS="$BUILD/bin/bench_image_metrics"
# case, scene, size, reference spp (0: the stored reference tests/data/hard/<case>_ref.exr)
CASES="sun_window scenes/hard/sun_window.json 32x24 0
parapet_roof scenes/hard/parapet_roof.json 48x36 4096"
echo "$CASES" | while read -r name scene size refspp; do
  out=out/bench-hard/$name
  mkdir -p "$out"
  w=${size%x*} h=${size#*x}
  if [ "$refspp" = 0 ]; then
    cp "tests/data/hard/${name}_ref.exr" "$out/ref.exr"
  else
    "$BIN" render "$scene" --method path --width "$w" --height "$h" --spp "$refspp" --threads "$THREADS" -o "$out/ref.exr" -q
  fi
  bench/cycles/run_cycles.sh "$scene" "$out/ref.exr" "$out/cycles" --spp 1024,4096 --threads "$THREADS" > "$out/cycles.log"
  "$BIN" render "$scene" --method hybrid --width "$w" --height "$h" --threads "$THREADS" -o "$out/hybrid.exr" -q
  echo "$name: Cycles 4096 spp against radray's path reference: $("$METRICS" "$out/ref.exr" "$out/cycles/cycles_spp4096.exr")"
  echo "$name: hybrid against Cycles 4096 spp: $("$METRICS" "$out/cycles/cycles_spp4096.exr" "$out/hybrid.exr")"
done

#!/usr/bin/env bash
# The glass sphere in the Cornell box (scenes/cornell-glass, issue 18) against Blender
# Cycles: a path-traced reference made by radray, radray's path tracer, hybrid and
# Whitted at time budgets against it (`radray compare`), and Cycles' Glass BSDF at a
# ladder of sample counts against the same reference (run_cycles.sh). Bench only, never
# CI; small images, since the machine is shared.
#
#   bench/cycles/run_glass.sh [--size 64] [--reference-relmse 2e-4] [--reference-time 120] [--budgets 1,4]
#                             [--cycles-spp 64,256,1024]
#
# Writes out/bench-glass/{radray,cycles}/ and prints both results tables.
set -euo pipefail
cd "$(dirname "$0")/../.."
SIZE=64 REFREL=2e-4 REFTIME=120 BUDGETS=1,4 CSPP=64,256,1024 THREADS=2
while [ $# -gt 0 ]; do
  case "$1" in
    --size) SIZE=$2; shift 2 ;;
    --reference-relmse) REFREL=$2; shift 2 ;;
    --reference-time) REFTIME=$2; shift 2 ;;
    --budgets) BUDGETS=$2; shift 2 ;;
    --cycles-spp) CSPP=$2; shift 2 ;;
    --threads) THREADS=$2; shift 2 ;;
    *) echo "usage: $0 [--size N] [--reference-relmse E] [--reference-time S] [--budgets S,...] [--cycles-spp N,...] [--threads T]" >&2; exit 2 ;;
  esac
done
BUILD="${RADRAY_BUILD_DIR:-build}"
BIN="$BUILD/bin/radray"
[ -x "$BIN" ] || { echo "missing $BIN: build radray first" >&2; exit 1; }
SCENE=scenes/cornell-glass/scene.json OUT=out/bench-glass
mkdir -p "$OUT"
"$BIN" compare "$SCENE" --methods path,hybrid,whitted --width "$SIZE" --height "$SIZE" --threads "$THREADS" \
  --time-budgets "$BUDGETS" --reference-relmse "$REFREL" --reference-time "$REFTIME" --out "$OUT/radray" -q
bench/cycles/run_cycles.sh "$SCENE" "$OUT/radray/reference.exr" "$OUT/cycles" --spp "$CSPP" --threads "$THREADS"
echo "reference noise (relMSE): $("$BUILD/bin/bench_image_metrics" --meta noise_relmse "$OUT/radray/reference.exr")"
cat "$OUT/radray/results.csv"

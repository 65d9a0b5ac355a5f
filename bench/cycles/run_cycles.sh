#!/usr/bin/env bash
# Renders one radray scene with Blender Cycles at a ladder of sample counts and measures
# each image against a reference EXR with radray's metrics (core/metrics via
# bench_image_metrics). Bench only, never CI. Settings: bench/cycles/README.md.
#
#   bench/cycles/run_cycles.sh SCENE REF.exr OUTDIR [--spp 16,64,256] [--threads 2] [--seed 0]
#
# SCENE is exported with `radray export-cycles` at REF.exr's size. Writes OUTDIR/export.json,
# OUTDIR/cycles_spp<N>.exr/.png, OUTDIR/cycles.jsonl (Blender's timings) and
# OUTDIR/results.csv in `radray compare`'s columns (method,setting,spp,seconds,relmse,rmse,ssim;
# seconds = bpy.ops.render.render wall time: Cycles' scene sync + BVH + path tracing, not
# Blender's start-up or the Python scene build), plus OUTDIR/timings.csv with those too.
set -euo pipefail
cd "$(dirname "$0")/../.."
[ $# -ge 3 ] || { echo "usage: $0 SCENE REF.exr OUTDIR [--spp N,N,...] [--threads T] [--seed S]" >&2; exit 2; }
SCENE=$1 REF=$2 OUT=$3
shift 3
SPP=16,64,256 THREADS=2 SEED=0
while [ $# -gt 0 ]; do
  case "$1" in
    --spp) SPP=$2; shift 2 ;;
    --threads) THREADS=$2; shift 2 ;;
    --seed) SEED=$2; shift 2 ;;
    *) echo "unknown option '$1'" >&2; exit 2 ;;
  esac
done
BUILD="${RADRAY_BUILD_DIR:-build}"
BIN="$BUILD/bin/radray" METRICS="$BUILD/bin/bench_image_metrics"
for b in "$BIN" "$METRICS"; do [ -x "$b" ] || { echo "missing $b: build radray and bench_image_metrics first" >&2; exit 1; }; done
command -v blender >/dev/null || { echo "blender is not installed: run bench/cycles/setup.sh" >&2; exit 1; }
[ -f "$REF" ] || { echo "no reference '$REF'" >&2; exit 1; }
mkdir -p "$OUT"

# Export at the reference's size.
read -r W H < <("$METRICS" --size "$REF")
"$BIN" export-cycles "$SCENE" -o "$OUT/export.json" --width "$W" --height "$H" -q

rm -f "$OUT/cycles.jsonl"
t0=$(date +%s.%N)
blender -b --factory-startup --python-exit-code 1 -P bench/cycles/build_scene.py -- \
  "$OUT/export.json" "$OUT/cycles" --spp "$SPP" --threads "$THREADS" --seed "$SEED" \
  > "$OUT/blender.log" 2>&1 || { tail -20 "$OUT/blender.log" >&2; echo "blender failed (log: $OUT/blender.log)" >&2; exit 1; }
t1=$(date +%s.%N)
grep "cycles-export: approx" "$OUT/blender.log" | sort -u >&2 || true

# Timings per render, from Blender's JSON lines (no Python needed outside Blender).
{
  echo "spp,seconds_render,seconds_build,blender_process_seconds"
  sed -E 's/.*"spp": ([0-9]+),.*"seconds_render": ([0-9.e-]+), "seconds_build": ([0-9.e-]+),.*/\1,\2,\3/' \
    "$OUT/cycles.jsonl" | awk -v a="$t0" -v b="$t1" '{ printf("%s,%.3f\n", $0, b - a) }'
} > "$OUT/timings.csv"

echo "method,setting,spp,seconds,relmse,rmse,ssim" > "$OUT/results.csv"
tail -n +2 "$OUT/timings.csv" | while IFS=, read -r spp sec _ _; do
  m=$("$METRICS" "$REF" "$OUT/cycles_spp$spp.exr" | tail -1)
  echo "cycles,spp$spp,$spp,$sec,$(echo "$m" | cut -d, -f2-)"
done >> "$OUT/results.csv"
cat "$OUT/results.csv"

#!/usr/bin/env bash
# The outside peer row of the benchmark suite (issue 4): Blender Cycles beside radray's
# path tracer and hybrid, on the same scenes, image size, threads and reference, run
# back to back in one session so the time ratios are fair. Bench only, never CI:
# `bench/run_suite.sh --with-cycles` calls it, or run it alone:
#
#   bench/cycles/run_peer.sh [--size 64] [--budgets 0.25,0.5,1,2,4] [--path-budgets 0.5,1,2,4,8,16]
#                            [--fixed 1] [--reference-time 40] [--cycles-spp 16,64,256,1024]
#                            [--threads 2] [--scenes cornell-box,...]
#
# Per scene: a copy of the scene with a one-pixel box pixel filter (Cycles has no tent),
# `radray compare` of the path tracer at --path-budgets (longer than the suite's, so that
# it reaches 1e-3 where Cycles does) against a path-traced reference of that copy made in
# the same run, the hybrid at --budgets against that same reference, then Cycles at the
# sample ladder against it too (bench/cycles/run_cycles.sh). Writes out/bench-cycles/<scene>/ and
# out/bench-cycles/summary.md (the rows for BENCHMARKS.md). Settings: bench/cycles/README.md.
set -euo pipefail
cd "$(dirname "$0")/../.."
SIZE=64 BUDGETS=0.25,0.5,1,2,4 PBUDGETS=0.5,1,2,4,8,16 FIXED=1 REFTIME=40 CSPP=16,64,256,1024 THREADS=2
SCENES=cornell-box,cornell-mirror,window-room,heightfield
while [ $# -gt 0 ]; do
  case "$1" in
    --size) SIZE=$2; shift 2 ;;
    --budgets) BUDGETS=$2; shift 2 ;;
    --path-budgets) PBUDGETS=$2; shift 2 ;;
    --fixed) FIXED=$2; shift 2 ;;
    --reference-time) REFTIME=$2; shift 2 ;;
    --cycles-spp) CSPP=$2; shift 2 ;;
    --threads) THREADS=$2; shift 2 ;;
    --scenes) SCENES=$2; shift 2 ;;
    *) echo "usage: $0 [--size N] [--budgets S,...] [--path-budgets S,...] [--fixed S] [--reference-time S] [--cycles-spp N,...] [--threads T] [--scenes A,B]" >&2; exit 2 ;;
  esac
done
# RADRAY_BUILD_DIR: the build whose radray exports (export-cycles) and bench_image_metrics
# measure; RADRAY_BIN (default: that build's radray) renders radray's rows and the reference.
BUILD="${RADRAY_BUILD_DIR:-build}"
EXPORT_BIN="$BUILD/bin/radray"
BIN="${RADRAY_BIN:-$EXPORT_BIN}"
for b in "$BIN" "$EXPORT_BIN" "$BUILD/bin/bench_image_metrics"; do
  [ -x "$b" ] || { echo "missing $b: build radray and bench_image_metrics first (scripts/build.sh)" >&2; exit 1; }
done
"$EXPORT_BIN" export-cycles --help > /dev/null || { echo "$EXPORT_BIN has no export-cycles: rebuild it" >&2; exit 1; }
command -v blender >/dev/null || { echo "blender is not installed: run bench/cycles/setup.sh" >&2; exit 1; }
OUT=out/bench-cycles
mkdir -p "$OUT"
SUMMARY="$OUT/summary.md"
BLENDER=$(blender -b --factory-startup --version 2>/dev/null | head -1)
{
  echo "Command: \`bench/cycles/run_peer.sh --size $SIZE --budgets $BUDGETS --path-budgets $PBUDGETS --fixed $FIXED --reference-time $REFTIME --cycles-spp $CSPP --threads $THREADS --scenes $SCENES\`"
  echo "($(date -u '+%Y-%m-%d %H:%M UTC'), $BLENDER, radray $BIN, load average $(cut -d' ' -f1-3 /proc/loadavg))"
  echo
  echo "| scene | method | seconds to relMSE 1e-2 | to 1e-3 | relMSE at ${FIXED} s | time to 1e-2 / path's | to 1e-3 / path's | reference noise |"
  echo "|---|---|---|---|---|---|---|---|"
} > "$SUMMARY"

for name in ${SCENES//,/ }; do
  src=""
  for f in scenes/"$name"/scene.json scenes/"$name"/scene.xml; do [ -f "$f" ] && src=$f && break; done
  [ -n "$src" ] || { echo "no scene scenes/$name/scene.json or scene.xml" >&2; exit 1; }
  dir="$OUT/$name"
  mkdir -p "$dir"
  echo "== $name" >&2
  # The box-filter copy (same geometry; the copy lives elsewhere, so no file references).
  if grep -qE '"(file|image)"|filename' "$src"; then echo "$src references files: not supported here" >&2; exit 1; fi
  ext=${src##*.}
  scene="$dir/scene_box.$ext"
  sed -E -e 's/"filter": *"(tent|gaussian)"/"filter": "box"/' -e 's/<rfilter type="(tent|gaussian)"/<rfilter type="box"/' \
    "$src" > "$scene"
  "$EXPORT_BIN" export-cycles "$scene" -o "$dir/check.json" -q
  grep -q '"filter":"box"' "$dir/check.json" || { echo "$scene: could not switch the pixel filter to box" >&2; exit 1; }

  "$BIN" compare "$scene" --methods path --width "$SIZE" --height "$SIZE" --threads "$THREADS" \
    --time-budgets "$PBUDGETS" --reference-relmse 2e-4 --reference-time "$REFTIME" --out "$dir/radray" -q
  "$BIN" compare "$scene" --methods hybrid --width "$SIZE" --height "$SIZE" --threads "$THREADS" \
    --time-budgets "$BUDGETS" --reference "$dir/radray/reference.exr" --out "$dir/radray-hybrid" -q
  bench/cycles/run_cycles.sh "$scene" "$dir/radray/reference.exr" "$dir/cycles" --spp "$CSPP" --threads "$THREADS" > /dev/null
  noise=$("$BUILD/bin/bench_image_metrics" --meta noise_relmse "$dir/radray/reference.exr")
  # One CSV: radray's runs, then Cycles'. Per method, sorted by seconds, log-log
  # interpolation of error against time (as bench/run_suite.sh does).
  { cat "$dir/radray/results.csv"; tail -n +2 "$dir/radray-hybrid/results.csv"; tail -n +2 "$dir/cycles/results.csv"; } \
    > "$dir/results.csv"
  awk -F, -v scene="$name" -v fixed="$FIXED" -v noise="${noise:-?}" '
    NR == 1 { next }
    { n[$1]++; t[$1, n[$1]] = $4; e[$1, n[$1]] = $5; if (!($1 in seen)) { seen[$1] = 1; order[++m] = $1 } }
    function sortm(meth,   i, j, x) {
      for (i = 2; i <= n[meth]; i++)
        for (j = i; j > 1 && t[meth, j - 1] > t[meth, j]; j--) {
          x = t[meth, j]; t[meth, j] = t[meth, j - 1]; t[meth, j - 1] = x
          x = e[meth, j]; e[meth, j] = e[meth, j - 1]; e[meth, j - 1] = x
        }
    }
    function reach(meth, target,   i, t0, t1, e0, e1, f) {
      for (i = 1; i <= n[meth]; i++) {
        if (e[meth, i] <= target) {
          if (i == 1) return t[meth, 1];
          t0 = log(t[meth, i - 1]); t1 = log(t[meth, i]); e0 = log(e[meth, i - 1]); e1 = log(e[meth, i]);
          if (e1 == e0) return t[meth, i];
          f = (log(target) - e0) / (e1 - e0);
          return exp(t0 + f * (t1 - t0));
        }
      }
      return -1;
    }
    function at(meth, s,   i, f) {  # error at time s, log-log between the runs around it
      if (s < t[meth, 1] || s > t[meth, n[meth]]) return "outside the runs";
      for (i = 2; i <= n[meth]; i++)
        if (t[meth, i] >= s) {
          f = (log(s) - log(t[meth, i - 1])) / (log(t[meth, i]) - log(t[meth, i - 1]));
          return sprintf("%.3g", exp(log(e[meth, i - 1]) + f * (log(e[meth, i]) - log(e[meth, i - 1]))));
        }
      return sprintf("%.3g", e[meth, n[meth]]);
    }
    function show(x) { return x < 0 ? "not reached" : sprintf("%.2f", x) }
    END {
      for (k = 1; k <= m; k++) sortm(order[k]);
      p2 = reach("path", 1e-2); p3 = reach("path", 1e-3);
      for (k = 1; k <= m; k++) {
        meth = order[k]; r2 = reach(meth, 1e-2); r3 = reach(meth, 1e-3);
        q2 = (p2 > 0 && r2 > 0) ? sprintf("%.2f", r2 / p2) : "";
        q3 = (p3 > 0 && r3 > 0) ? sprintf("%.2f", r3 / p3) : "";
        printf("| %s | %s | %s | %s | %s | %s | %s | %s |\n", scene, meth, show(r2), show(r3), at(meth, fixed), q2, q3, noise);
      }
    }' "$dir/results.csv" >> "$SUMMARY"
done
{
  echo
  echo "Cycles' render times (bpy.ops.render.render: scene sync, BVH build and path tracing) per sample count,"
  echo "beside the Python scene build and the whole Blender process (start-up, build, every render, EXR writes):"
  echo
  echo "| scene | spp: seconds | scene build | Blender process |"
  echo "|---|---|---|---|"
  for name in ${SCENES//,/ }; do
    t="$OUT/$name/cycles/timings.csv"
    [ -f "$t" ] || continue
    awk -F, -v scene="$name" 'NR > 1 { s = s sprintf("%s%d: %.2f", (s == "" ? "" : ", "), $1, $2); b = $3; p = $4 }
      END { printf("| %s | %s | %.3f s | %.1f s |\n", scene, s, b, p) }' "$t"
  done
} >> "$SUMMARY"
cat "$SUMMARY"

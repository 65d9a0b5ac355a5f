#!/usr/bin/env bash
# The benchmark suite (issue 4): `radray compare` over the scenes of scenes/ (not the
# hard cases) at a ladder of time budgets, then, per scene and method, the time to reach
# relMSE 1e-2 and 1e-3 (log-log interpolation between the runs around it), the
# hybrid's speed-up over the path tracer to the same error, and the error each method
# reaches in a fixed budget. Writes out/bench-suite/<scene>/ (the compare reports) and
# out/bench-suite/summary.md (the rows for BENCHMARKS.md, with this command).
#
#   bench/run_suite.sh [--size 96] [--budgets 0.25,0.5,1,2,4] [--fixed 1] [--reference-time 60] [--with-cycles]
#
# --with-cycles (opt-in, never in CI): then also the Blender Cycles peer rows
# (bench/cycles/run_peer.sh, same size, budgets and fixed time; needs bench/cycles/setup.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
SIZE=96 BUDGETS=0.25,0.5,1,2,4 FIXED=1 REFTIME=60 METHODS=whitted,path,radiosity,hybrid CYCLES=0
while [ $# -gt 0 ]; do
  case "$1" in
    --size) SIZE=$2; shift 2 ;;
    --budgets) BUDGETS=$2; shift 2 ;;
    --fixed) FIXED=$2; shift 2 ;;
    --reference-time) REFTIME=$2; shift 2 ;;
    --methods) METHODS=$2; shift 2 ;;
    --with-cycles) CYCLES=1; shift ;;
    *) echo "usage: $0 [--size N] [--budgets S,S,...] [--fixed S] [--reference-time S] [--methods A,B] [--with-cycles]" >&2; exit 2 ;;
  esac
done
BIN="${RADRAY_BUILD_DIR:-build}/bin/radray"
[ -x "$BIN" ] || { echo "build first: scripts/build.sh" >&2; exit 1; }
OUT=out/bench-suite
mkdir -p "$OUT"
SUMMARY="$OUT/summary.md"
{
  echo "Command: \`bench/run_suite.sh --size $SIZE --budgets $BUDGETS --fixed $FIXED --reference-time $REFTIME$([ "$CYCLES" = 1 ] && echo " --with-cycles")\`"
  echo "($(date -u '+%Y-%m-%d %H:%M UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg))"
  echo
  echo "| scene | method | seconds to relMSE 1e-2 | to 1e-3 | relMSE in ${FIXED} s | speed-up over path to 1e-3 |"
  echo "|---|---|---|---|---|---|"
} > "$SUMMARY"

for scene in scenes/*/scene.json scenes/*/scene.xml; do
  [ -f "$scene" ] || continue
  name=$(basename "$(dirname "$scene")")
  dir="$OUT/$name"
  echo "== $name" >&2
  "$BIN" compare "$scene" --methods "$METHODS" --width "$SIZE" --height "$SIZE" \
    --time-budgets "$BUDGETS" --reference-relmse 2e-4 --reference-time "$REFTIME" --out "$dir" -q
  # Per method: sort the runs by seconds; interpolate log(error) against log(seconds).
  awk -F, -v scene="$name" -v fixed="$FIXED" '
    NR == 1 { next }
    { n[$1]++; t[$1, n[$1]] = $4; e[$1, n[$1]] = $5; if (!($1 in seen)) { seen[$1] = 1; order[++m] = $1 } }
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
    function at(meth, s,   i, best) {  # error of the run whose time is closest to s
      best = 1;
      for (i = 2; i <= n[meth]; i++) if ((t[meth, i] - s)^2 < (t[meth, best] - s)^2) best = i;
      return sprintf("%.3g (run of %.2f s)", e[meth, best], t[meth, best]);
    }
    function show(x) { return x < 0 ? "not reached" : sprintf("%.2f", x) }
    END {
      p3 = reach("path", 1e-3);
      for (k = 1; k <= m; k++) {
        meth = order[k]; r2 = reach(meth, 1e-2); r3 = reach(meth, 1e-3);
        sp = (meth == "hybrid" && p3 > 0 && r3 > 0) ? sprintf("%.2fx", p3 / r3) : "";
        printf("| %s | %s | %s | %s | %s | %s |\n", scene, meth, show(r2), show(r3), at(meth, fixed), sp);
      }
    }' "$dir/results.csv" >> "$SUMMARY"
done
if [ "$CYCLES" = 1 ]; then
  bench/cycles/run_peer.sh --size "$SIZE" --budgets "$BUDGETS" --fixed "$FIXED" --reference-time "$REFTIME"
  { echo; echo "Peer: Blender Cycles (out/bench-cycles/summary.md)"; echo; cat out/bench-cycles/summary.md; } >> "$SUMMARY"
fi
cat "$SUMMARY"

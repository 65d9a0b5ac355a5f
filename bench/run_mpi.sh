#!/usr/bin/env bash
# Views across MPI ranks (issue 21, docs/mpi.md): a walkthrough rendered by N ranks of one
# thread each (mpirun) against one process of one thread, at the same seed. Reports the
# wall time of each run (as the user sees it, mpirun's start included) and of its views
# alone (the single process: the sum of its "view i" stages; the ranks: their "render
# views" stage), and the ratios. Bench only, never CI; needs a build with RADRAY_MPI.
#
#   bench/run_mpi.sh [--scene scenes/cornell-box/scene.xml] [--views scenes/cornell-box/walkthrough.json]
#                    [--size 256] [--ranks 2] [--repeat 2]
#
# Writes out/bench-mpi/ (the images, each run's --stats JSON) and out/bench-mpi/summary.md
# (the rows for BENCHMARKS.md, with this command). Runs alternate (1 rank, N ranks, ...)
# so that a change in the machine's load reaches both; the best of each is reported.
set -euo pipefail
cd "$(dirname "$0")/.."
SCENE=scenes/cornell-box/scene.xml VIEWS=scenes/cornell-box/walkthrough.json SIZE=256 RANKS=2 REPEAT=2
while [ $# -gt 0 ]; do
  case "$1" in
    --scene) SCENE=$2; shift 2 ;;
    --views) VIEWS=$2; shift 2 ;;
    --size) SIZE=$2; shift 2 ;;
    --ranks) RANKS=$2; shift 2 ;;
    --repeat) REPEAT=$2; shift 2 ;;
    *) echo "usage: $0 [--scene S] [--views V] [--size N] [--ranks N] [--repeat N]" >&2; exit 2 ;;
  esac
done
BIN="${RADRAY_BUILD_DIR:-build}/bin/radray"
[ -x "$BIN" ] || { echo "build first: scripts/build.sh" >&2; exit 1; }
command -v mpirun > /dev/null || { echo "mpirun not found: scripts/deps.sh installs openmpi-bin" >&2; exit 1; }
MPIRUN=(mpirun --oversubscribe -np "$RANKS")
[ "$(id -u)" = 0 ] && MPIRUN+=(--allow-run-as-root)
OUT=out/bench-mpi
rm -rf "$OUT" && mkdir -p "$OUT"
ARGS=(render "$SCENE" --views "$VIEWS" --width "$SIZE" --height "$SIZE" --threads 1 --seed 1 -q)

# The views' wall time from a --stats file: the "render views" stage, else the sum of "view i".
views_seconds() {
  python3 -c 'import json, sys
s = json.load(open(sys.argv[1]))["seconds"]
print(s["render views"] if "render views" in s else sum(v for k, v in s.items() if k.startswith("view ")))' "$1"
}
now() { date +%s.%N; }

best1= bestN= views1= viewsN=
for r in $(seq 1 "$REPEAT"); do
  t0=$(now)
  "$BIN" "${ARGS[@]}" -o "$OUT/one_r${r}_{i}.exr" --stats "$OUT/one_r$r.json"
  t1=$(now)
  "${MPIRUN[@]}" "$BIN" "${ARGS[@]}" -o "$OUT/ranks_r${r}_{i}.exr" --stats "$OUT/ranks_r$r.json"
  t2=$(now)
  w1=$(echo "$t1 - $t0" | bc) wN=$(echo "$t2 - $t1" | bc)
  v1=$(views_seconds "$OUT/one_r$r.json") vN=$(views_seconds "$OUT/ranks_r$r.json")
  echo "run $r: 1 rank ${w1} s (views ${v1} s), $RANKS ranks ${wN} s (views ${vN} s)" >&2
  # Bit for bit the same views (the EXR header's capDate aside: compare the pixels' bytes).
  for f in "$OUT"/one_r"${r}"_*.exr; do
    g=${f/one_r/ranks_r}
    [ "$(tail -c 65536 "$f" | md5sum)" = "$(tail -c 65536 "$g" | md5sum)" ] || echo "warning: $f and $g differ" >&2
  done
  if [ -z "$best1" ] || [ "$(echo "$w1 < $best1" | bc)" = 1 ]; then best1=$w1; fi
  if [ -z "$bestN" ] || [ "$(echo "$wN < $bestN" | bc)" = 1 ]; then bestN=$wN; fi
  if [ -z "$views1" ] || [ "$(echo "$v1 < $views1" | bc)" = 1 ]; then views1=$v1; fi
  if [ -z "$viewsN" ] || [ "$(echo "$vN < $viewsN" | bc)" = 1 ]; then viewsN=$vN; fi
done
nviews=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["counters"]["views"])' "$OUT/one_r1.json")
{
  echo "Command: \`bench/run_mpi.sh --scene $SCENE --views $VIEWS --size $SIZE --ranks $RANKS --repeat $REPEAT\`"
  echo "($(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg); best of $REPEAT alternating runs)"
  echo
  echo "| run | wall, s | views, s |"
  echo "|---|---|---|"
  echo "| 1 rank x 1 thread, $nviews views at ${SIZE}x${SIZE} | $best1 | $views1 |"
  echo "| $RANKS ranks x 1 thread | $bestN | $viewsN |"
  printf '| speed-up | %.2fx | %.2fx |\n' "$(echo "$best1 / $bestN" | bc -l)" "$(echo "$views1 / $viewsN" | bc -l)"
} > "$OUT/summary.md"
cat "$OUT/summary.md"

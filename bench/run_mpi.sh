#!/usr/bin/env bash
# Views across MPI ranks (issue 21, docs/mpi.md): a walkthrough rendered by N ranks of one
# thread each (mpirun) against one process of one thread, at the same seed. Reports the
# wall time of each run (as the user sees it, mpirun's start included) and of its views
# alone (the single process: the sum of its "view i" stages; the ranks: their "render
# views" stage), the ratios, and the CPU seconds each run used (user + sys of every
# process): on a shared machine whose other work leaves fewer free cores than ranks, the
# wall ratio measures the load; CPU / wall says how many cores a run got. Bench only,
# never CI; needs a build with RADRAY_MPI.
#
#   bench/run_mpi.sh [--scene scenes/cornell-box/scene.xml] [--views scenes/cornell-box/walkthrough.json]
#                    [--size 256] [--ranks 2] [--repeat 2] [--setsid]
#
# --setsid starts the single process and every rank in a session of its own (setsid -w).
# Linux's autogroup scheduler (/proc/sys/kernel/sched_autogroup_enabled) shares the CPU
# between sessions, not threads: without it the N ranks share one session's slice of a
# machine other sessions load, as the one process does, and the ratio cannot exceed 1 there.
#
# Writes out/bench-mpi/ (the images, each run's --stats JSON) and out/bench-mpi/summary.md
# (the rows for BENCHMARKS.md, with this command). Runs alternate (1 rank, N ranks, ...)
# so that a change in the machine's load reaches both; the best of each is reported.
set -euo pipefail
cd "$(dirname "$0")/.."
SCENE=scenes/cornell-box/scene.xml VIEWS=scenes/cornell-box/walkthrough.json SIZE=256 RANKS=2 REPEAT=2 SETSID=()
while [ $# -gt 0 ]; do
  case "$1" in
    --scene) SCENE=$2; shift 2 ;;
    --views) VIEWS=$2; shift 2 ;;
    --size) SIZE=$2; shift 2 ;;
    --ranks) RANKS=$2; shift 2 ;;
    --repeat) REPEAT=$2; shift 2 ;;
    --setsid) SETSID=(setsid -w); shift ;;
    *) echo "usage: $0 [--scene S] [--views V] [--size N] [--ranks N] [--repeat N] [--setsid]" >&2; exit 2 ;;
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

# CPU seconds (user + sys) a command and its children used.
cpu_of() { /usr/bin/time -f "%U %S" -o "$OUT/cpu.txt" "$@"; awk '{print $1 + $2}' "$OUT/cpu.txt"; }

best1= bestN= views1= viewsN= cpu1= cpuN=
for r in $(seq 1 "$REPEAT"); do
  t0=$(now)
  c1=$(cpu_of "${SETSID[@]}" "$BIN" "${ARGS[@]}" -o "$OUT/one_r${r}_{i}.exr" --stats "$OUT/one_r$r.json")
  t1=$(now)
  cN=$(cpu_of "${MPIRUN[@]}" "${SETSID[@]}" "$BIN" "${ARGS[@]}" -o "$OUT/ranks_r${r}_{i}.exr" --stats "$OUT/ranks_r$r.json")
  t2=$(now)
  w1=$(echo "$t1 - $t0" | bc) wN=$(echo "$t2 - $t1" | bc)
  v1=$(views_seconds "$OUT/one_r$r.json") vN=$(views_seconds "$OUT/ranks_r$r.json")
  echo "run $r ($(cut -d' ' -f1 /proc/loadavg) load): 1 rank ${w1} s (views ${v1} s, CPU ${c1} s), $RANKS ranks ${wN} s (views ${vN} s, CPU ${cN} s)" >&2
  # Bit for bit the same views (the EXR header's capDate aside: compare the pixels' bytes).
  for f in "$OUT"/one_r"${r}"_*.exr; do
    g=${f/one_r/ranks_r}
    [ "$(tail -c 65536 "$f" | md5sum)" = "$(tail -c 65536 "$g" | md5sum)" ] || echo "warning: $f and $g differ" >&2
  done
  if [ -z "$best1" ] || [ "$(echo "$w1 < $best1" | bc)" = 1 ]; then best1=$w1; fi
  if [ -z "$bestN" ] || [ "$(echo "$wN < $bestN" | bc)" = 1 ]; then bestN=$wN; fi
  if [ -z "$views1" ] || [ "$(echo "$v1 < $views1" | bc)" = 1 ]; then views1=$v1; fi
  if [ -z "$viewsN" ] || [ "$(echo "$vN < $viewsN" | bc)" = 1 ]; then viewsN=$vN; fi
  if [ -z "$cpu1" ] || [ "$(echo "$c1 < $cpu1" | bc)" = 1 ]; then cpu1=$c1; fi
  if [ -z "$cpuN" ] || [ "$(echo "$cN < $cpuN" | bc)" = 1 ]; then cpuN=$cN; fi
done
ranks=$(python3 -c 'import json, sys
c = json.load(open(sys.argv[1]))["counters"]
print(", ".join(str(c.get("mpi.rank_%d.views" % r, 0)) for r in range(c["mpi.ranks"])))' "$OUT/ranks_r1.json")
nviews=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["counters"]["views"])' "$OUT/one_r1.json")
{
  echo "Command: \`bench/run_mpi.sh --scene $SCENE --views $VIEWS --size $SIZE --ranks $RANKS --repeat $REPEAT$([ ${#SETSID[@]} -gt 0 ] && echo " --setsid")\`"
  echo "($(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg); best of $REPEAT alternating runs)"
  echo
  echo "| run | wall, s | views, s | CPU, s | cores it got (CPU / wall) |"
  echo "|---|---|---|---|---|"
  printf '| 1 rank x 1 thread, %s views at %sx%s | %.2f | %.2f | %.2f | %.2f |\n' "$nviews" "$SIZE" "$SIZE" \
    "$best1" "$views1" "$cpu1" "$(echo "$cpu1 / $best1" | bc -l)"
  printf '| %s ranks x 1 thread | %.2f | %.2f | %.2f | %.2f |\n' "$RANKS" "$bestN" "$viewsN" "$cpuN" \
    "$(echo "$cpuN / $bestN" | bc -l)"
  printf '| ratio (1 rank / %s ranks) | %.2fx | %.2fx | %.2f | |\n' "$RANKS" "$(echo "$best1 / $bestN" | bc -l)" \
    "$(echo "$views1 / $viewsN" | bc -l)" "$(echo "$cpu1 / $cpuN" | bc -l)"
  echo
  echo "Views per rank (run 1): $ranks."
} > "$OUT/summary.md"
cat "$OUT/summary.md"

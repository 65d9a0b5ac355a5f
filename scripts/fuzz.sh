#!/usr/bin/env bash
# Builds the libFuzzer targets with clang in build-fuzz/ (libraries instrumented with
# fuzzer-no-link + ASan + UBSan) and runs each on its seed corpus fuzz/corpus/<target>/.
#   scripts/fuzz.sh          short run: 20 s per target
#   scripts/fuzz.sh --ci     what CI runs: 20,000 inputs per target (2,000 for the slow
#                            OBJ one) from -seed=1 and the seeds alone, so the run is the
#                            same on every machine (a prefix of any longer such run)
#   scripts/fuzz.sh --long   >= 100,000 executions per target (-runs=100000)
#   FUZZ_TARGETS='fuzz_obj_mesh' scripts/fuzz.sh --long   one target (or a list)
# New inputs go to build-fuzz/corpus/<target>/ (the checked-in seeds stay as they are);
# crashes are written to build-fuzz/crashes/<target>/ and make the script fail.
set -euo pipefail
cd "$(dirname "$0")/.."
RADRAY_CLANG_DEPS=1 bash scripts/deps.sh
ROOT=$PWD
MODE=short
[[ "${1:-}" == "--long" ]] && MODE=long
[[ "${1:-}" == "--ci" ]] && MODE=ci
JOBS=${JOBS:-2}

cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_COMPILER=clang++ -DRADRAY_FUZZ=ON -DRADRAY_BUILD_TESTS=OFF -DRADRAY_BUILD_BENCH=OFF \
  -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer" >/dev/null
TARGETS="${FUZZ_TARGETS:-fuzz_json_scene fuzz_mitsuba_scene fuzz_pbrt_scene fuzz_obj_mesh fuzz_solution fuzz_gltf_scene}"  # FUZZ_TARGETS: a subset
cmake --build build-fuzz -j "$JOBS" --target $TARGETS radray_cli

# The solution target's seed: the solved solution of its fixed scene.
mkdir -p fuzz/corpus/fuzz_solution
[[ -f fuzz/corpus/fuzz_solution/room.sol ]] || \
  ASAN_OPTIONS=detect_leaks=0 build-fuzz/bin/radray solve tests/data/cli/room.json \
    -o fuzz/corpus/fuzz_solution/room.sol --elements 8 --solver dense -q

export ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
status=0
for t in $TARGETS; do
  work=build-fuzz/corpus/$t crashes=build-fuzz/crashes/$t
  if [[ $MODE == ci ]]; then work=build-fuzz/corpus-ci/$t; rm -rf "$work"; fi  # the seeds only, every time
  mkdir -p "$work" "$crashes"
  dict=()
  [[ -f fuzz/$t.dict ]] && dict=(-dict=fuzz/$t.dict)
  case $MODE in
    long) limit=(-runs=100000) ;;
    ci) if [[ $t == fuzz_obj_mesh ]]; then limit=(-runs=2000 -seed=1); else limit=(-runs=20000 -seed=1); fi ;;
    *) limit=(-max_total_time=20) ;;
  esac
  echo "== $t ($MODE)"
  if ! build-fuzz/bin/$t "$work" "fuzz/corpus/$t" "${dict[@]}" "${limit[@]}" -max_len=16384 -timeout=10 \
       -rss_limit_mb=4096 -artifact_prefix="$crashes/" -print_final_stats=1 2>build-fuzz/$t.log; then
    echo "   FAILED: see build-fuzz/$t.log and $crashes/"; status=1
  fi
  grep -E "stat::number_of_executed_units|Done [0-9]+ runs|ERROR" build-fuzz/$t.log | head -3 | sed 's/^/   /'
done
exit $status

#!/usr/bin/env bash
# ASan + UBSan build of the whole test suite with clang in build-asan/, then ctest.
#   scripts/sanitize.sh           every test
#   scripts/sanitize.sh --quick   a subset CI runs: the core loaders, the hard cases and
#                                 the raytrace unit tests (minutes, not an hour)
# Any sanitizer report fails the test it happens in (halt_on_error).
set -euo pipefail
cd "$(dirname "$0")/.."
RADRAY_CLANG_DEPS=1 bash scripts/deps.sh
QUICK=0
[[ "${1:-}" == "--quick" ]] && QUICK=1
JOBS=${JOBS:-2}

# No Python module: an ASan-instrumented extension cannot load into an uninstrumented
# python3 (the ASan runtime must come first); the C++ tests cover the code it calls.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DRADRAY_BUILD_BENCH=OFF -DRADRAY_BUILD_PYTHON=OFF \
  -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null

# Leaks of third-party singletons (TBB, Embree, OIIO) at exit are not ours: no leak check.
# new_delete_type_mismatch=0: Debian's OpenImageIO 2.4 deletes its TextureSystemImpl
# through the base class inside OIIO::TextureSystem::destroy (a sized delete of 1 byte
# for a 184-byte object: frames #0-#1 are in libOpenImageIO), which every textured
# scene reaches; the check cannot be suppressed by library, so it is off.
export ASAN_OPTIONS=detect_leaks=0:halt_on_error=1:abort_on_error=0:new_delete_type_mismatch=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1

if [[ $QUICK == 1 ]]; then
  cmake --build build-asan -j "$JOBS" --target test_core test_hard radray_cli
  # The perturbation suite (Invariance.*) renders about 70 images through code the rest
  # of the subset already runs; under ASan it would add minutes, so the full run has it.
  ctest --test-dir build-asan --output-on-failure -L 'core|hard' -E 'DISABLED|Invariance\.' "$@" 2>&1 | tail -40
  exit "${PIPESTATUS[0]}"
fi
cmake --build build-asan -j "$JOBS"
ctest --test-dir build-asan --output-on-failure -j "$JOBS"

#!/usr/bin/env bash
# Source checks run by scripts/test.sh before the build (issue 20, "Habits"):
#  1. every tracked C++ file is formatted by Debian 12's clang-format-14 with the
#     checked-in .clang-format (fix: clang-format-14 -i FILE, or --fix for all);
#  2. Embree, CGAL and OpenImageIO headers are included only in their home files
#     (docs/architecture.md): raytrace/accel.cpp, radiosity/mesher_cdt.cpp,
#     core/image_io.cpp and core/texture.cpp. Tests, benches and tools may use them.
set -euo pipefail
cd "$(dirname "$0")/.."
FMT="${CLANG_FORMAT:-clang-format-14}"
if ! command -v "$FMT" >/dev/null; then
  echo "check_source: $FMT not found (scripts/deps.sh installs clang-format-14)" >&2
  exit 1
fi
mapfile -t files < <(git ls-files '*.cpp' '*.h')
if [ "${1:-}" = --fix ]; then
  "$FMT" -i "${files[@]}"
  echo "check_source: formatted ${#files[@]} files"
  exit 0
fi
bad=()
for f in "${files[@]}"; do
  if ! "$FMT" --dry-run -Werror "$f" >/dev/null 2>&1; then bad+=("$f"); fi
done
if [ ${#bad[@]} -gt 0 ]; then
  echo "check_source: ${#bad[@]} file(s) differ from .clang-format ($FMT):" >&2
  printf '  %s\n' "${bad[@]}" >&2
  echo "check_source: run 'bash scripts/check_source.sh --fix'" >&2
  exit 1
fi
status=0
home() {  # home PATTERN WHAT FILE...: the pattern may appear only in the listed files
  local pattern="$1" what="$2"
  shift 2
  local f
  while IFS= read -r f; do
    local ok=0 h
    for h in "$@"; do [ "$f" = "$h" ] && ok=1; done
    if [ $ok = 0 ]; then
      echo "check_source: $f includes $what; only $* may" >&2
      status=1
    fi
  done < <(git grep -lE "^[[:space:]]*#[[:space:]]*include[[:space:]]*[<\"]$pattern" -- \
             core raytrace radiosity integrate apps include python || true)
}
home 'embree3/' Embree raytrace/accel.cpp
home 'CGAL/' CGAL radiosity/mesher_cdt.cpp
home 'OpenImageIO/' OpenImageIO core/image_io.cpp core/texture.cpp
[ $status = 0 ] && echo "check_source: ${#files[@]} files formatted; Embree, CGAL and OIIO headers at home"
exit $status

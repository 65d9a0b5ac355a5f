#!/usr/bin/env bash
# Checks that each heavy third-party library's headers appear only in its home files
# (DESIGN.md section 4): Embree behind raytrace/accel.cpp, CGAL in the mesher, OpenImageIO
# in core's image I/O and textures, MPI in apps/mpi/mpi_cluster.cpp (docs/mpi.md). Scans
# the library and the program (include/, core/, raytrace/, radiosity/, integrate/, apps/);
# tests and bench/ may use them directly.
# Usage: scripts/check_includes.sh [source dir]. Exit status 1 lists each include found
# outside its home.
set -euo pipefail
cd "${1:-$(dirname "$0")/..}"

status=0
# check <what> <include pattern (grep -E)> <home file>...
check() {
  local what="$1" pattern="$2"
  shift 2
  local file
  while IFS= read -r file; do
    local home=0 h
    for h in "$@"; do
      if [ "$file" = "$h" ]; then home=1; fi
    done
    if [ "$home" = 0 ]; then
      grep -nE "$pattern" "$file" | sed "s|^|$file:|; s|\$|  <- $what belongs in: $*|" >&2
      status=1
    fi
  done < <(grep -rlE "$pattern" include core raytrace radiosity integrate apps \
             --include='*.h' --include='*.hpp' --include='*.cpp' --include='*.cc' | sort)
}

check Embree '^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"]embree[0-9]*/' raytrace/accel.cpp
check CGAL '^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"]CGAL/' radiosity/mesher_cdt.cpp
check OpenImageIO '^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"](OpenImageIO|OpenEXR|Imath)/' \
  core/image_io.cpp core/texture.cpp
check MPI '^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"]mpi\.h[>"]' apps/mpi/mpi_cluster.cpp

if [ "$status" = 0 ]; then
  echo "check_includes: Embree, CGAL, OpenImageIO and MPI appear only in their home files"
fi
exit "$status"

#!/usr/bin/env bash
# Installs the Debian 12 packages radray builds and tests with. Idempotent:
# installs only what is missing, after one `apt-get update`.
set -euo pipefail

PKGS=(
  build-essential cmake ninja-build ccache pkg-config
  libembree-dev libopenimageio-dev libopenexr-dev libglm-dev
  libcgal-dev libtbb-dev libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libassimp-dev libpugixml-dev libcli11-dev libfmt-dev
  libtinygltf-dev  # the glTF loader; header only to us (core/tiny_gltf_impl.cpp)
  zlib1g-dev       # pbrt-v4 .ply.gz meshes
  # The Python module (python/, docs/python.md) and its pytest tests; Debian's python3.
  pybind11-dev python3-dev python3-numpy python3-pytest
  # The binary under mpirun (RADRAY_MPI, docs/mpi.md): Open MPI's headers and mpirun.
  libopenmpi-dev openmpi-bin
  # scripts/check_source.sh: the format every C++ file is checked against.
  clang-format-14
)
# scripts/sanitize.sh and scripts/fuzz.sh build with clang and its sanitizer runtimes.
if [ "${RADRAY_CLANG_DEPS:-0}" = 1 ]; then
  PKGS+=(clang libclang-rt-14-dev llvm-14)
fi

missing=()
for p in "${PKGS[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "deps: all ${#PKGS[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
echo "deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"

#!/usr/bin/env bash
# Installs Debian's blender package (3.4.1 in Debian 12) for the Cycles peer row of the
# benchmark suite. Bench only: never called by scripts/deps.sh or CI.
set -euo pipefail
if command -v blender >/dev/null 2>&1; then
  blender -b --factory-startup --version 2>/dev/null | head -1
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get install -y --no-install-recommends blender || { $SUDO apt-get update && $SUDO apt-get install -y --no-install-recommends blender; }
blender -b --factory-startup --version 2>/dev/null | head -1

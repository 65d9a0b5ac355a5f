#!/usr/bin/env bash
# Sets up, builds and runs the whole default test suite (ctest). Longer suites carry
# ctest labels and are excluded here; see README.md for their commands.
set -euo pipefail
cd "$(dirname "$0")/.."
# The compare report's screenshot test (tests/apps/test_compare_cli.cpp) renders the page
# in Debian's headless chromium; it fails, by design, when chromium is missing. Idempotent.
if ! dpkg-query -W -f='${Status}' chromium 2>/dev/null | grep -q "install ok installed"; then
  SUDO=""
  if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
  echo "test: installing chromium (for the report screenshot test)"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends chromium
fi
bash scripts/build.sh
# Formatting and the dependency homes (scripts/check_source.sh), after the build has
# installed the packages, before any test.
bash scripts/check_source.sh
BUILD_DIR="${RADRAY_BUILD_DIR:-build}"
cd "$BUILD_DIR"
ctest --output-on-failure -j "$(nproc)" --label-exclude slow "$@"

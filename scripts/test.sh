#!/usr/bin/env bash
# The README's test command: installs what is missing, checks the formatting, builds, runs
# every test.
#   scripts/test.sh              Release build in build/, whole suite
#   scripts/test.sh --sanitize   address+undefined sanitizer build in build-asan/
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/format.sh" --check

if [ "${1:-}" = "--sanitize" ]; then
  export HAIR4D_BUILD_DIR="${HAIR4D_BUILD_DIR:-$root/build-asan}"
  "$root/scripts/build.sh" -DHAIR4D_SANITIZE=ON -DHAIR4D_BUILD_BENCHMARKS=OFF
  export ASAN_OPTIONS=detect_leaks=1
else
  export HAIR4D_BUILD_DIR="${HAIR4D_BUILD_DIR:-$root/build}"
  "$root/scripts/build.sh"
fi

cd "$HAIR4D_BUILD_DIR"
ctest --output-on-failure -j "${HAIR4D_JOBS:-$(nproc)}" --timeout 600

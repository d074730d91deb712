#!/usr/bin/env bash
# Configures and builds hair4d (Release) into build/ (or $HAIR4D_BUILD_DIR).
# Extra arguments are passed to CMake, e.g. -DHAIR4D_SANITIZE=ON.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${HAIR4D_BUILD_DIR:-$root/build}"
jobs="${HAIR4D_JOBS:-$(nproc)}"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build" -j "$jobs"
echo "build: $build/apps/hair4d"

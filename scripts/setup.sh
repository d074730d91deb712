#!/usr/bin/env bash
# Installs the Debian 12 packages hair4d needs, only those that are missing.
# Works as root or through sudo; running it twice changes nothing.
#   scripts/setup.sh --fuzz   also clang and libFuzzer (for scripts/fuzz.sh)
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libopencv-dev          # images, video I/O, filtering, GCGraph max-flow, calibration
  libceres-dev           # non-linear least squares (tracking, bundle adjustment)
  libopenexr-dev         # depth and orientation maps
  libvtk9-dev            # .vtp / .pvd mesh sequences
  libflann-dev           # kd-tree nearest neighbours
  libeigen3-dev
  libgtest-dev libgmock-dev
  libbenchmark-dev
  libcli11-dev           # command line (BSD-3)
  nlohmann-json3-dev     # rig.json, run.json (MIT)
  ffmpeg                 # ffprobe/ffmpeg for inspecting and making capture videos
  time                   # /usr/bin/time -v for peak memory in scripts/bench.sh
  clang-format-14        # the format check of scripts/test.sh (.clang-format)
)
if [ "${1:-}" = "--fuzz" ]; then
  packages+=(
    clang                # the fuzz build (scripts/fuzz.sh)
    libclang-rt-14-dev   # libFuzzer (libclang_rt.fuzzer), ASan/UBSan runtimes
  )
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages are installed"
  exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
  sudo=()
elif command -v sudo >/dev/null 2>&1; then
  sudo=(sudo)
else
  echo "error: setup: missing packages (${missing[*]}) and neither root nor sudo is available" >&2
  exit 1
fi

echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -q
"${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"

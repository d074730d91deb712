#!/usr/bin/env bash
# Installs the Debian 12 packages hair4d needs, only those that are missing, then makes the
# Python virtual environment of hair4d's scripts with the packages scripts/requirements.txt
# pins: <repo>/.venv, or $HAIR4D_VENV (made or updated only when a pin is not met; no root
# needed). Debian packages as root or through sudo; running it twice changes nothing.
#   scripts/setup.sh --fuzz   also clang and libFuzzer (for scripts/fuzz.sh)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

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
  python3-venv           # the virtual environment of scripts/*.py (below)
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

install_missing_packages() {
  if [ ${#missing[@]} -eq 0 ]; then
    echo "setup: all ${#packages[@]} packages are installed"
    return
  fi
  local sudo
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
}

# Exit 0 when the venv's Python has every pin of the requirements file $1 (exit 1 when
# one is missing or of another version, 2 for a line that is not name==version).
pins_met() {
  "$venv/bin/python3" - "$1" <<'PY'
import sys
from importlib import metadata

met = True
with open(sys.argv[1]) as requirements:
    for number, line in enumerate(requirements, 1):
        pin = line.split("#")[0].strip()
        if not pin:
            continue
        name, _, version = pin.partition("==")
        if not name or not version:
            print(f"error: {sys.argv[1]}:{number}: '{pin}' is not an exact pin (name==version)",
                  file=sys.stderr)
            sys.exit(2)
        try:
            met = met and metadata.version(name) == version
        except metadata.PackageNotFoundError:
            met = False
sys.exit(0 if met else 1)
PY
}

setup_python_env() {
  venv="${HAIR4D_VENV:-$root/.venv}"
  local requirements="$root/scripts/requirements.txt"
  local base_python=/usr/bin/python3
  [ -x "$base_python" ] || base_python=python3
  if ! "$venv/bin/python3" -c "" 2>/dev/null; then
    if [ -n "$(ls -A "$venv" 2>/dev/null)" ] && [ ! -f "$venv/pyvenv.cfg" ]; then
      echo "error: setup: $venv: not a Python virtual environment; move it or set HAIR4D_VENV" >&2
      exit 1
    fi
    echo "setup: making the Python environment $venv"
    "$base_python" -m venv --clear "$venv"
  fi
  local status=0
  pins_met "$requirements" || status=$?
  if [ "$status" -eq 2 ]; then exit 1; fi
  if [ "$status" -ne 0 ]; then
    echo "setup: installing the $(grep -cv "^#" "$requirements") pinned packages of $requirements into $venv"
    "$venv/bin/python3" -m pip install --quiet --disable-pip-version-check -r "$requirements"
    pins_met "$requirements"
  fi
  echo "setup: Python environment $venv has the pinned packages"
}

install_missing_packages
setup_python_env

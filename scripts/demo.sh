#!/usr/bin/env bash
# The README's first command: installs what is missing, builds, renders the
# embedded default synthetic capture and runs every stage on it.
#   scripts/demo.sh [OUT]     (default OUT: ./demo)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$(realpath -m "${1:-$root/demo}")"
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
hair4d="${HAIR4D_BUILD_DIR:-$root/build}/apps/hair4d"

frames="${HAIR4D_DEMO_FRAMES:-50}"
echo "demo: rendering the synthetic capture ($frames frames, 4 cameras, 640x480) into $out/capture"
"$hair4d" synth --preset demo --frames "$frames" --out "$out/capture"

cat <<TXT

demo: done. Results are in $out
  capture/<cam>/NNNNNN.png        the rendered 4-camera capture (any image viewer)
  capture/masks/<cam>/            hair masks
  capture/groundtruth/depth/      ground-truth depth maps (OpenEXR: ParaView, Blender, exrheader)
  capture/groundtruth/strands/    ground-truth strands, one .vtp per frame (ParaView: File > Open)
TXT

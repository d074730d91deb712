#!/usr/bin/env bash
# The README's first command: installs what is missing, builds, renders the
# embedded default synthetic capture and runs every stage on it:
# synth -> run (reconstruct + track) -> eval -> report (one HTML page of it all).
#   scripts/demo.sh [OUT]     (default OUT: ./demo)
# HAIR4D_DEMO_FRAMES (default 20) sets the number of frames.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$(realpath -m "${1:-$root/demo}")"
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
hair4d="${HAIR4D_BUILD_DIR:-$root/build}/apps/hair4d"
frames="${HAIR4D_DEMO_FRAMES:-20}"

echo "demo: 1/4 rendering the synthetic capture ($frames frames, 4 cameras, 640x480) into $out/capture"
"$hair4d" synth --preset demo --frames "$frames" --out "$out/capture"
echo "demo: 2/4 reconstructing and tracking into $out/recon"
"$hair4d" run --save-orientation --capture "$out/capture" --out "$out/recon"
echo "demo: 3/4 scoring against the ground truth"
"$hair4d" eval --capture "$out/capture" --out "$out/recon"
echo "demo: 4/4 writing the report page"
"$hair4d" report --quiet "$out/recon"

cat <<TXT

demo: done. Results are in $out
  recon/report/index.html              one page of the run, figures and pictures: open it in a web browser
  capture/<cam>/NNNNNN.png             the rendered 4-camera capture (any image viewer)
  capture/masks/<cam>/                 hair masks;  capture/groundtruth/: true depth, orientation, strands
  recon/depth/<cam>/NNNNNN.exr         depth maps (OpenEXR: ParaView, Blender, GIMP; 'exrheader' for attributes)
  recon/orientation/<cam>/NNNNNN.png   orientation previews (hue = orientation, brightness = confidence)
  recon/meshes/NNNNNN.vtp              per-frame meshes (ParaView: File > Open)
  recon/sequence/hair.pvd              the tracked mesh sequence: ParaView > File > Open, then Play
  recon/strands/strands.pvd            hair strands with lasting ids: ParaView (colour by strand_id), then Play
  recon/strands/strands.usd            the same strands for Blender: File > Import > Universal Scene Description
  recon/run.json, recon/eval.json      seconds per stage, figures per frame, accuracy in mm
  recon/support/, recon/unchecked/     working maps of the depth-ordering check (docs/FORMATS.md)

Start with the report page: open $out/recon/report/index.html in a web browser.
TXT

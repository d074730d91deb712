#!/usr/bin/env bash
# The project's benchmark entry point (speed and memory are measured here, not in tests).
#   scripts/bench.sh            Google Benchmarks + the full pipeline on 640x480 synthetic captures
#   scripts/bench.sh --micro    Google Benchmarks only
#   scripts/bench.sh --pipeline the full pipeline only
# Environment: HAIR4D_BENCH_FRAMES (default 10) frames per capture, HAIR4D_BENCH_DIR
# (default build/bench) for data and results.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/build.sh" >/dev/null
build="${HAIR4D_BUILD_DIR:-$root/build}"
hair4d="$build/apps/hair4d"
dir="${HAIR4D_BENCH_DIR:-$build/bench}"
frames="${HAIR4D_BENCH_FRAMES:-10}"
mkdir -p "$dir"
echo "bench: $(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores, $(free -g | awk '/Mem/ {print $2}') GiB"

[ "${1:-}" = "--pipeline" ] || for b in synth_render_bench orientation_bench cost_bench stereo_mrf_bench head_tracker_bench; do
  [ -x "$build/tests/bench/$b" ] || continue
  echo "== $b"
  "$build/tests/bench/$b" --benchmark_out="$dir/$b.json" --benchmark_out_format=json
done
[ "${1:-}" = "--micro" ] && exit 0

run_case() {  # name, synth arguments
  local name="$1"; shift
  local capture="$dir/$name/capture" out="$dir/$name/out"
  echo "== pipeline: $name ($*, $frames frames, 640x480, 4 cameras)"
  "$hair4d" synth --quiet --frames "$frames" --out "$capture" "$@"
  rm -rf "$out"
  /usr/bin/time -v "$hair4d" run --quiet --capture "$capture" --out "$out" 2>"$dir/$name/time.txt" \
    | tail -n 8
  grep -E "Maximum resident set size|Elapsed \(wall" "$dir/$name/time.txt"
  python3 - "$out/run.json" <<'PY'
import json, sys
run = json.load(open(sys.argv[1]))
frames = run["frames"]
n = len(frames)
total = {}
for f in frames.values():
    for stage, s in f["seconds"].items():
        total[stage] = total.get(stage, 0.0) + s
print("seconds per frame: " + ", ".join(f"{k} {v / n:.2f}" for k, v in sorted(total.items())))
print(f"peak memory (run.json): {run['peak_memory_bytes'] / 1e6:.0f} MB")
PY
  # cam0 is the reference the figures of docs/BENCHMARKS.md are for (run computes every view).
  "$hair4d" eval --quiet --reference cam0 --capture "$capture" --out "$out" | tail -n 20
}

run_case front_demo --preset demo --rig front
run_case back_curly --preset curly --rig back
# Footage-like (issue 22): sensor noise of σ 3 grey levels (a 640x480 global-shutter sensor of
# ~10k e- full well at 4x gain, ~10 e- per grey level: shot noise 2.3-3.2 DN on hair at 20-40 %
# of full scale, read noise ~0.3 DN) and motion blur over a 4 ms shutter (0.4 of the 10 ms frame interval).
run_case front_noisy --preset demo --rig front --noise 3 --motion-blur
# Render-like (issue 22): noise correlated over ~3 px, as a denoised path-traced render's or
# compressed video's, at σ 8 grey levels, on the back of wavy hair. Over 20 frames it made the
# tracker jitter at 2.25x the truth's before the noise-sized image-track window, close to the
# 2.7x seen on independent path-traced renders (docs/notes/2026-12-25-grainy-noise.md).
run_case back_grainy --preset wavy --rig back --noise 8 --noise-grain 3 --motion-blur
echo "bench: results in $dir"

#!/usr/bin/env bash
# Fuzzes the input parsers with libFuzzer (docs/FUZZING.md): builds the targets of
# fuzz/ with clang, -fsanitize=fuzzer,address,undefined, in build-fuzz/ (or
# $HAIR4D_FUZZ_BUILD_DIR), then runs each for SECONDS on a working copy of its
# seed corpus fuzz/corpus/<target>/.
#   scripts/fuzz.sh [SECONDS] [TARGET...]   SECONDS per target (default 120);
#                                           targets: rig_json image_decode capture timestamps
# Installs clang and libFuzzer first if missing (scripts/setup.sh --fuzz).
# Per target: log in <build>/fuzz-logs/<target>.log, findings (crash-*, leak-*,
# timeout-*, oom-*) in <build>/findings/<target>/. Prints one line per target
# (seconds, executions, coverage, corpus, findings) and exits non-zero if any
# target found something.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-120}"
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
  echo "error: scripts/fuzz.sh: SECONDS must be a positive integer (got '$seconds')" >&2
  exit 2
fi
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(rig_json image_decode capture timestamps)

"$root/scripts/setup.sh" --fuzz

build="${HAIR4D_FUZZ_BUILD_DIR:-$root/build-fuzz}"
if [ ! -f "$build/CMakeCache.txt" ]; then
  CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DHAIR4D_FUZZ=ON -DHAIR4D_BUILD_TESTS=OFF -DHAIR4D_BUILD_BENCHMARKS=OFF
fi
ninja -C "$build" -j "${HAIR4D_JOBS:-2}" "${targets[@]/%/_fuzzer}"

mkdir -p "$build/fuzz-logs"
status=0
printf '%-14s %8s %12s %8s %8s %8s %s\n' target seconds executions cov features corpus findings
for t in "${targets[@]}"; do
  corpus="$build/fuzz-corpus/$t"
  findings="$build/findings/$t"
  log="$build/fuzz-logs/$t.log"
  mkdir -p "$corpus" "$findings"
  set +e
  (cd "$findings" && "$build/fuzz/${t}_fuzzer" -max_total_time="$seconds" -timeout=10 \
      -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$findings/" \
      "$corpus" "$root/fuzz/corpus/$t") > "$log" 2>&1
  rc=$?
  set -e
  execs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | tail -1 | awk '{print $2}')
  done_line=$(grep -E '^#[0-9]+[[:space:]]+DONE' "$log" | tail -1)
  cov=$(sed -n 's/.*cov: \([0-9]*\).*/\1/p' <<< "$done_line")
  ft=$(sed -n 's/.*ft: \([0-9]*\).*/\1/p' <<< "$done_line")
  n_corpus=$(find "$corpus" -type f | wc -l)
  n_findings=$(find "$findings" -type f | wc -l)
  printf '%-14s %8s %12s %8s %8s %8s %s\n' "$t" "$seconds" "${execs:-?}" "${cov:-?}" \
    "${ft:-?}" "$n_corpus" "$n_findings"
  if [ "$rc" -ne 0 ] || [ "$n_findings" -gt 0 ]; then
    echo "  $t: libFuzzer exit $rc, findings in $findings, log $log" >&2
    status=1
  fi
done
exit $status

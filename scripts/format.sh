#!/usr/bin/env bash
# Formats every C++ file of the repository with .clang-format (clang-format 14, from
# scripts/setup.sh).
#   scripts/format.sh           rewrite the files in place
#   scripts/format.sh --check   change nothing; list the files that differ and fail if any
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
format=clang-format-14
if ! command -v "$format" >/dev/null 2>&1; then
  echo "error: $format: not installed; run scripts/setup.sh" >&2
  exit 1
fi
mapfile -t files < <(git ls-files '*.h' '*.cc')
if [ "${1:-}" = "--check" ]; then
  bad=()
  for f in "${files[@]}"; do
    "$format" --dry-run --Werror "$f" >/dev/null 2>&1 || bad+=("$f")
  done
  if [ ${#bad[@]} -gt 0 ]; then
    echo "error: ${#bad[@]} files are not formatted as .clang-format says; run scripts/format.sh:" >&2
    printf '  %s\n' "${bad[@]}" >&2
    exit 1
  fi
  echo "format: ${#files[@]} files as .clang-format says"
else
  "$format" -i "${files[@]}"
  echo "format: formatted ${#files[@]} files"
fi

#!/usr/bin/env bash
# Runs every libFuzzer target for a bounded time on its seed corpus: scripts/fuzz.sh [seconds]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
shopt -s nullglob
status=0
for exe in build-san/tests/fuzz/*_fuzz; do
  name=$(basename "$exe" _fuzz)
  corpus=tests/fuzz/corpus/$name
  work=$(mktemp -d)
  cp -r "$corpus"/. "$work"/ 2>/dev/null || true
  echo "fuzz: $name for ${seconds}s"
  if ! "$exe" -max_total_time="$seconds" -max_len=65536 -artifact_prefix="build-san/$name-" "$work" > "build-san/$name.log" 2>&1; then
    echo "fuzz: $name FAILED; see build-san/$name.log and the crash artifact beside it" >&2
    tail -n 30 "build-san/$name.log" >&2
    status=1
  fi
  rm -rf "$work"
done
exit $status

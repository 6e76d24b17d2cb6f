#!/usr/bin/env bash
# The test job: install, check the house (file and function lengths), build, run every test (unit,
# regression, install, scripts), then the unit tests again under AddressSanitizer +
# UndefinedBehaviorSanitizer but those labelled asan_slow (tests/CMakeLists.txt: long simulated
# sessions, over a minute each there), then each fuzzer for a bounded time. Each stage's time is
# printed at its end with its user CPU (where the time goes: docs/benchmarks.md, "CI time").
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
stage_start=$start
stage_cpu=0
times_file=$(mktemp)
trap 'rm -f "$times_file"' EXIT
stage() {
  local now cpu
  now=$(date +%s)
  # the user CPU seconds of every finished child process so far: the second line of bash's
  # `times` ("XmY.YYYs ..."), written to a file because a subshell would not see them
  times > "$times_file"
  cpu=$(awk 'NR == 2 { split($1, p, /[ms]/); printf "%d", p[1] * 60 + p[2] }' "$times_file")
  echo "test.sh: $1 took $(( now - stage_start )) s ($(( cpu - stage_cpu )) s of user CPU)"
  stage_start=$now
  stage_cpu=$cpu
}
bash scripts/install-deps.sh
# the house: no source file over 800 lines, no function over 120, test files' helpers file-local
# and named apart within their area (scripts/check_house.py)
python3 scripts/check_house.py
bash scripts/build.sh release
stage "install, house check and release build"
(cd build && ctest --output-on-failure -j "$(nproc)")
stage "release tests"
# the report as a person sees it: a short evaluation, opened in headless Chromium
build/forcecap evaluate scenarios/ci -o build/eval-ci > build/eval-ci.log 2>&1 || { cat build/eval-ci.log; exit 1; }
bash scripts/check_report.sh build/eval-ci/report/index.html
stage "evaluation and report check"
bash scripts/build.sh sanitize
stage "sanitizer build"
(cd build-san && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  LSAN_OPTIONS=suppressions="$PWD/../tests/lsan.supp" \
  ctest --output-on-failure -j "$(nproc)" -L unit -LE asan_slow)
stage "sanitizer tests"
bash scripts/fuzz.sh "${FORCECAP_FUZZ_SECONDS:-30}"
stage "fuzzers"
echo "test.sh: all stages passed in $(( $(date +%s) - start )) s"

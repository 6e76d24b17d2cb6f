#!/usr/bin/env bash
# The test job: install, check the house (file and function lengths), build, run every test (unit,
# regression, install, scripts), then the unit tests again under AddressSanitizer +
# UndefinedBehaviorSanitizer but those labelled asan_slow (tests/CMakeLists.txt: long simulated
# sessions, over a minute each there), then each fuzzer for a bounded time. Each stage's time is
# printed at its end (where the time goes: docs/benchmarks.md, "CI time").
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
stage_start=$start
stage() {
  local now
  now=$(date +%s)
  echo "test.sh: $1 took $(( now - stage_start )) s"
  stage_start=$now
}
bash scripts/install-deps.sh
# the house: no source file over 800 lines, no function over 120 (scripts/check_house.py)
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

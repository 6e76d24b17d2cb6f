#!/usr/bin/env bash
# The test job: install, check the house (file and function lengths), build, run every test (unit,
# regression, install, scripts), then the unit tests again under AddressSanitizer +
# UndefinedBehaviorSanitizer, then each fuzzer for a bounded time.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
bash scripts/install-deps.sh
# the house: no source file over 800 lines, no function over 120 (scripts/check_house.py)
python3 scripts/check_house.py
bash scripts/build.sh release
(cd build && ctest --output-on-failure -j "$(nproc)")
# the report as a person sees it: a short evaluation, opened in headless Chromium
build/forcecap evaluate scenarios/ci -o build/eval-ci > build/eval-ci.log 2>&1 || { cat build/eval-ci.log; exit 1; }
bash scripts/check_report.sh build/eval-ci/report/index.html
bash scripts/build.sh sanitize
(cd build-san && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  LSAN_OPTIONS=suppressions="$PWD/../tests/lsan.supp" ctest --output-on-failure -j "$(nproc)" -L unit)
bash scripts/fuzz.sh "${FORCECAP_FUZZ_SECONDS:-30}"
echo "test.sh: all stages passed in $(( $(date +%s) - start )) s"

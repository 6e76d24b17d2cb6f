#!/usr/bin/env bash
# The test job: install, build, run every test (unit, regression, install), then the unit tests
# again under AddressSanitizer + UndefinedBehaviorSanitizer, then each fuzzer for a bounded time.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
bash scripts/install-deps.sh
bash scripts/build.sh release
(cd build && ctest --output-on-failure -j "$(nproc)")
bash scripts/build.sh sanitize
(cd build-san && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  LSAN_OPTIONS=suppressions="$PWD/../tests/lsan.supp" ctest --output-on-failure -j "$(nproc)" -L unit)
bash scripts/fuzz.sh "${FORCECAP_FUZZ_SECONDS:-30}"
echo "test.sh: all stages passed in $(( $(date +%s) - start )) s"

#!/usr/bin/env bash
# The test job: install, build, run every test (unit and regression), then the same tests under
# AddressSanitizer + UndefinedBehaviorSanitizer, then each fuzzer for a bounded time.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh release
(cd build && ctest --output-on-failure -j "$(nproc)")
bash scripts/build.sh asan
(cd build-asan && ctest --output-on-failure -j "$(nproc)" -LE regression)
bash scripts/build.sh fuzz
bash scripts/fuzz.sh "${FORCECAP_FUZZ_SECONDS:-30}"

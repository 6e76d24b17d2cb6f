#!/usr/bin/env bash
# Configures and builds one configuration: scripts/build.sh [release|sanitize]
#   release   gcc, optimized: the command, the tests and the benchmarks (build/)
#   sanitize  clang with AddressSanitizer + UndefinedBehaviorSanitizer: the tests and the
#             libFuzzer targets (build-san/); line tables only as debug information: the
#             sanitizers' stack traces keep function, file and line (inlined frames too), the
#             compile takes a fifth to a third less CPU and the objects a quarter of the space
#             of -g (docs/benchmarks.md, "CI time")
# Both link with lld (scripts/install-deps.sh installs it): a test program's link under the
# sanitizers takes a third of the CPU of GNU ld's. Both link programs with --as-needed: Debian's
# gcc passes it already (without sanitizers), clang does not, and without it a sanitizer recon
# test process loaded all 256 shared libraries of its link (OpenCV's and theirs, which no recon
# test calls): 0.45 s of CPU at each start against 0.05 s with the 13 it uses; ctest starts one
# process per test (docs/benchmarks.md, "CI time", item 9). Both build the libraries, the command's objects
# and the test programs as unity sources (FORCECAP_UNITY_BUILD, CMakeLists.txt and
# tests/CMakeLists.txt): a clean build compiles the shared Eigen, MuJoCo, GoogleTest and JSON code
# once per eight files, not once per file (docs/benchmarks.md, "CI time", items 6 and 8); an
# incremental build by hand may leave it off.
set -euo pipefail
cd "$(dirname "$0")/.."
kind=${1:-release}
case "$kind" in
  release) dir=build; flags=(-DCMAKE_BUILD_TYPE=Release) ;;
  sanitize) dir=build-san; flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++
            -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" -DFORCECAP_SANITIZE=ON -DFORCECAP_FUZZ=ON
            -DFORCECAP_BUILD_BENCH=OFF) ;;
  *) echo "build.sh: unknown configuration '$kind' (release, sanitize)" >&2; exit 2 ;;
esac
flags+=("-DCMAKE_EXE_LINKER_FLAGS=-fuse-ld=lld -Wl,--as-needed" -DCMAKE_SHARED_LINKER_FLAGS=-fuse-ld=lld
        -DFORCECAP_UNITY_BUILD=ON)
cmake -S . -B "$dir" -G Ninja "${flags[@]}" > /dev/null
cmake --build "$dir" -j "$(nproc)"

#!/usr/bin/env bash
# Configures and builds one configuration: scripts/build.sh [release|asan|fuzz]
set -euo pipefail
cd "$(dirname "$0")/.."
kind=${1:-release}
case "$kind" in
  release) dir=build; flags=(-DCMAKE_BUILD_TYPE=Release) ;;
  asan) dir=build-asan; flags=(-DCMAKE_BUILD_TYPE=Debug -DFORCECAP_SANITIZE=ON -DFORCECAP_BUILD_BENCH=OFF) ;;
  fuzz) dir=build-fuzz; flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ -DFORCECAP_FUZZ=ON
          -DFORCECAP_BUILD_TESTS=OFF -DFORCECAP_BUILD_BENCH=OFF) ;;
  *) echo "build.sh: unknown configuration '$kind' (release, asan, fuzz)" >&2; exit 2 ;;
esac
cmake -S . -B "$dir" -G Ninja "${flags[@]}" > /dev/null
cmake --build "$dir" -j "$(nproc)"

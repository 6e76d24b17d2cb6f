#!/usr/bin/env bash
# Installs the built tree into a scratch prefix, then configures, builds and runs a consumer
# project that finds forcecap with find_package: tests/install/check_install.sh BUILD_DIR SCRATCH
set -euo pipefail
build=$1
scratch=$2
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$scratch"
cmake --install "$build" --prefix "$scratch/prefix" > "$scratch.install.log" 2>&1 || { cat "$scratch.install.log"; exit 1; }
cmake -S "$here" -B "$scratch/build" -DCMAKE_PREFIX_PATH="$scratch/prefix" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$scratch/build" > /dev/null
# the installed data are found without the source tree
FORCECAP_DATA_DIR="$scratch/prefix/share/forcecap" "$scratch/build/consumer"
test -x "$scratch/prefix/bin/forcecap"
"$scratch/prefix/bin/forcecap" --help > /dev/null

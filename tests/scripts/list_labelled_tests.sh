#!/usr/bin/env bash
# Lists the tests of a build's tests folder that carry a label (`ctest -N -L LABEL`), from a
# folder of its own. ctest writes Testing/Temporary/LastTest.log in the folder it runs in, even
# with -N: run inside the build tree, this listing, itself a test, would replace the log of the
# ctest run that started it.
# usage: list_labelled_tests.sh CTEST TESTS_DIR LABEL
set -euo pipefail
ctest=$1 tests_dir=$2 label=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf 'subdirs("%s")\n' "$tests_dir" > "$tmp/CTestTestfile.cmake"
cd "$tmp"
"$ctest" -N -L "$label"

#!/usr/bin/env bash
# The main job: install, build, then `forcecap evaluate` on the default suite: simulate,
# reconstruct, score, print the table, write out/evaluate/evaluation.json and the HTML report.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh release
build/forcecap evaluate --suite scenarios/eval -o out/evaluate

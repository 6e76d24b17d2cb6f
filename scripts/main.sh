#!/usr/bin/env bash
# The main job: install, build, then run the default evaluation suite on the rig.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh release
build/forcecap simulate --suite scenarios/eval -o out/eval

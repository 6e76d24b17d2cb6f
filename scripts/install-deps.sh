#!/usr/bin/env bash
# Installs the Debian 12 packages forcecap builds and tests with. Idempotent: does nothing when
# everything is already there.
set -euo pipefail
packages=(cmake ninja-build g++ clang libclang-rt-14-dev lld pkg-config
  libmujoco-dev libeigen3-dev libglfw3-dev libopencv-dev libnlopt-cxx-dev
  libgtest-dev libbenchmark-dev libosmesa6-dev libqhull-dev nlohmann-json3-dev libyaml-cpp-dev
  libevemu-dev libevdev-dev libxwiimote-dev xvfb chromium python3)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "install-deps: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

#!/usr/bin/env bash
# Installs the Debian packages sylva needs that are missing, then configures and
# builds sylva in Release into ${SYLVA_BUILD_DIR:-build}. Works as root (no sudo
# needed) and as a user with sudo. Sourced by quickstart.sh and test.sh.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

SYLVA_BUILD_DIR=${SYLVA_BUILD_DIR:-build}
packages=(g++ cmake ninja-build pkg-config
          libeigen3-dev libnanoflann-dev doctest-dev
          libceres-dev libcgal-dev libgeographiclib-dev libsvm-dev libsvm-tools libpugixml-dev
          libigraph-dev libopencv-features2d-dev libopencv-imgcodecs-dev gdal-bin
          python3 python3-venv python3-pip)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  if [ "$(id -u)" -eq 0 ]; then sudo=(); else sudo=(sudo); fi
  "${sudo[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi

jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B "$SYLVA_BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release ${SYLVA_CMAKE_ARGS:-} >&2
cmake --build "$SYLVA_BUILD_DIR" -j "$jobs" >&2

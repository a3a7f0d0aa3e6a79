#!/usr/bin/env bash
# kNN benchmark: builds bench_knn (Release, -DSYLVA_BUILD_BENCH=ON), runs it, runs the
# Python peers (small_gicp, pgeof, Open3D) on the very same float32 points, and prints
# one side-by-side table.
#
#   tests/bench/run_knn.sh [BUILD_DIR]            (default: build-bench beside the sources)
#   env: POINTS (1000000), K (20), THREADS (1,2), REPEAT (3), PEERS (small_gicp,pgeof,open3d)
#
# The peers live in a venv BUILD_DIR/benchenv (created on first use: pip install
# small-gicp pgeof open3d numpy). Open3D's wheel needs libusb-1.0 (Debian: libusb-1.0-0).
# Timings are wall-clock, best of REPEAT; on a shared machine run it when it is idle.
set -euo pipefail
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$src/build-bench}"
points="${POINTS:-1000000}"
k="${K:-20}"
threads="${THREADS:-1,2}"
repeat="${REPEAT:-3}"
peers="${PEERS:-small_gicp,pgeof,open3d}"

cmake -S "$src" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSYLVA_BUILD_BENCH=ON >/dev/null
ninja -C "$build" bench_knn >/dev/null

venv="$build/benchenv"
# shellcheck source=benchenv.sh
. "$src/tests/bench/benchenv.sh"
bench_venv "$venv" "small_gicp, pgeof, numpy" small-gicp pgeof open3d numpy
if [[ ",$peers," == *",open3d,"* ]] && ! "$venv/bin/python" -c "import open3d" 2>/dev/null; then
  echo "run_knn.sh: open3d does not import (missing libusb-1.0? apt-get install libusb-1.0-0); skipping it" >&2
  peers="$(echo ",$peers," | sed 's/,open3d,/,/; s/^,//; s/,$//')"
fi

npy="$build/knn_forest.npy"
"$build/tests/bench/bench_knn" --points "$points" --k "$k" --threads "$threads" --repeat "$repeat" --npy "$npy" \
  | tee "$build/knn_sylva.txt"
"$venv/bin/python" "$src/tests/bench/bench_knn_peers.py" "$npy" --k "$k" --threads "$threads" --repeat "$repeat" \
  --peers "$peers" --sylva "$build/knn_sylva.txt"

#!/usr/bin/env bash
# Ground-filter benchmark: builds bench_filter (Release, -DSYLVA_BUILD_BENCH=ON), which
# simulates a forest ULS cloud of POINTS points, times sylva's TIN densification on 1
# and 2 threads and a bare CGAL Delaunay triangulation of the same points; then runs
# the cloth simulation filter (CSF, PyPI cloth-simulation-filter) on the same LAS file
# and PCL's progressive morphological filter (approximate on all points, exact on the
# first 100k; bench_pcl, built when libpcl-dev is installed) on the same LAS file,
# and prints one table.
#
#   tests/bench/run_filter.sh [BUILD_DIR]        (default: build-bench beside the sources)
#   env: POINTS (1000000), REPEAT (3), BIG (e.g. 10000000: also time sylva on that many)
#
# The peer lives in a venv BUILD_DIR/benchenv (created on first use). Timings are
# wall-clock, best of REPEAT, with the CPU time of that run; OMP_NUM_THREADS=1 for CSF.
set -euo pipefail
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$src/build-bench}"
points="${POINTS:-1000000}"
repeat="${REPEAT:-3}"

cmake -S "$src" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSYLVA_BUILD_BENCH=ON >/dev/null
ninja -C "$build" bench_filter >/dev/null
ninja -C "$build" bench_pcl >/dev/null 2>&1 || true

venv="$build/benchenv"
# shellcheck source=benchenv.sh
. "$src/tests/bench/benchenv.sh"
bench_venv "$venv" "CSF, laspy, numpy" cloth-simulation-filter laspy numpy
las="$build/filter_bench_${points}.las"
"$build/tests/bench/bench_filter" --points "$points" --out "$las" --repeat "$repeat"
OMP_NUM_THREADS=1 REPEAT="$repeat" "$venv/bin/python" "$src/tests/bench/bench_filter_peers.py" "$las"
if [ -x "$build/tests/bench/bench_pcl" ]; then
  "$build/tests/bench/bench_pcl" pmf "$las" --repeat "$repeat"
else
  echo "PCL PMF: bench_pcl not built (apt-get install libpcl-dev)"
fi
if [ -n "${BIG:-}" ]; then
  echo "--- growth: $BIG points"
  "$build/tests/bench/bench_filter" --points "$BIG" --out "$build/filter_bench_${BIG}.las" --repeat 1
fi

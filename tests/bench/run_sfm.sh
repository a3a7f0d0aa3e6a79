#!/usr/bin/env bash
# Structure-from-motion benchmark: sylva's incremental reconstruction (bench_sfm) and
# COLMAP's incremental mapper (pycolmap, tests/bench/bench_sfm_colmap.py) on the very
# same simulated tracks of a >= 200-image UAV block; prints one side-by-side table
# (registered images, total s, s per registered image, the final stage = closing global
# bundle adjustment, a re-run global BA of the final model, reprojection RMS, camera-centre
# RMS vs truth after a similarity). Then, if the opensfm_berlin photos are there, COLMAP
# on those 3 real photos vs OpenSfM's stored reconstruction (and vs a sylva model when
# SYLVA_BERLIN_MODEL names a COLMAP text directory from `sylva-sfm --images`).
#
#   tests/bench/run_sfm.sh [BUILD_DIR]     (default: build-bench beside the sources)
#   env: SIDE (220 m: 374 photos), OVERLAP (0.8), THREADS (2), PYTHON (BUILD_DIR/pyenv/bin/python,
#        else build-lead/pyenv), BERLIN (1: also the real photos; 0: skip), SYLVA_BERLIN_MODEL
# pycolmap: `scripts/python_env.sh BUILD_DIR/pyenv` installs it (pip install pycolmap).
# Timings are wall-clock; on a shared machine note the load (printed with uptime).
set -euo pipefail
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$src/build-bench}"
side="${SIDE:-220}"
overlap="${OVERLAP:-0.8}"
threads="${THREADS:-2}"
py="${PYTHON:-$build/pyenv/bin/python}"
[ -x "$py" ] || py="$src/build-lead/pyenv/bin/python"
if ! "$py" -c "import pycolmap, numpy" 2>/dev/null; then
  echo "run_sfm.sh: $py cannot import pycolmap + numpy (scripts/python_env.sh $build/pyenv)" >&2
  exit 2
fi

cmake -S "$src" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSYLVA_BUILD_BENCH=ON >/dev/null
ninja -C "$build" bench_sfm >/dev/null

dir="$build/sfm_bench"
rm -rf "$dir" && mkdir -p "$dir"
echo "load before: $(uptime)"
"$build/tests/bench/bench_sfm" "$side" "$overlap" "$dir" "$threads" | tee "$dir/sylva.txt"
echo "load between: $(uptime)"
echo "COLMAP with its default mapper options (abs_pose_min_num_inliers 30):"
"$py" "$src/tests/bench/bench_sfm_colmap.py" "$dir" --threads "$threads" --json "$dir/table.json" 2>"$dir/colmap.log"
echo "load between: $(uptime)"
echo "COLMAP with sylva's resection threshold (abs_pose_min_num_inliers 15, as IncrementalOptions::min_resection_inliers):"
"$py" "$src/tests/bench/bench_sfm_colmap.py" "$dir" --threads "$threads" --min-inliers 15 --json "$dir/table15.json" \
  2>"$dir/colmap15.log" | tail -1
echo "load after: $(uptime)"

if [ "${BERLIN:-1}" = 1 ] && [ -d "$src/../shared/data/opensfm_berlin/images" -o -d /work/shared/data/opensfm_berlin/images ]; then
  data="$src/../shared/data/opensfm_berlin"
  [ -d "$data/images" ] || data=/work/shared/data/opensfm_berlin
  args=(--data "$data" --work "$build/sfm_berlin_colmap" --threads "$threads" --json "$build/sfm_berlin_colmap.json")
  [ -n "${SYLVA_BERLIN_MODEL:-}" ] && args+=(--sylva "$SYLVA_BERLIN_MODEL")
  "$py" "$src/tests/bench/sfm_berlin_colmap.py" "${args[@]}" 2>"$build/sfm_berlin_colmap.log"
fi

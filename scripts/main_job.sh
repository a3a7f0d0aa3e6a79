#!/usr/bin/env bash
# The main job on simulated sample data (run by scripts/quickstart.sh):
#   1. simulate a small leaf-on forest plot with known truth (ULS + a dense UAV image block),
#   2. inspect the ULS cloud,
#   3. filter ground and the canopy surface (progressive TIN densification),
#   4. rasterise the CHM and detect tree tops,
#   5. register the detected tops to the true stem map from a wrong initial pose
#      (tree-top graph registration), and compare clouds,
#   6. align the UAV image block (GNSS-only poses, metres off) to the ULS canopy surface
#      without ground control: hybrid bundle adjustment + ICP (sylva-align), printing
#      the before/after table.
# Steps whose tool is not built (a missing optional component) are skipped with a note.
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
cd "$(dirname "${BASH_SOURCE[0]}")/.."
tools="$build/tools"
out="$build/quickstart"
rm -rf "$out"
mkdir -p "$out"
have() { [ -x "$tools/$1" ]; }
step() { printf '\n== %s\n' "$*"; }

step "1. simulate a 60 x 60 m leaf-on plot (seed 1) with a dense image block -> $out/sim"
# 5 tie-point candidates per m2 (the preset has 0.1) so that each crown carries enough
# tie points for its top to be found in the tie-point canopy (step 6's tree-top table);
# 8 views per tie point on average keep the adjustment under a minute
"$tools/sylva-simulate" --preset leaf-on --seed 1 --scale 0.0036 --tie-density 5 --mean-views 8 \
  --out "$out/sim" --json "$out/simulate.json"

step "2. sylva-info uls.las"
"$tools/sylva-info" "$out/sim/uls.las" --json "$out/info.json"

if have sylva-ground; then
  step "3a. ground filter (TIN densification) -> ground.las"
  "$tools/sylva-ground" "$out/sim/uls.las" "$out/ground.las" --json "$out/ground.json"
fi
if have sylva-canopy; then
  step "3b. canopy filter (upside-down TIN densification) -> canopy.las"
  "$tools/sylva-canopy" "$out/sim/uls.las" "$out/canopy.las" --json "$out/canopy.json"
fi
if have sylva-raster && [ -f "$out/ground.las" ]; then
  step "4a. CHM raster"
  "$tools/sylva-raster" chm "$out/ground.las" "$out/chm.asc" --json "$out/chm.json"
fi
if have sylva-treetops && [ -f "$out/ground.las" ]; then
  step "4b. tree tops from the CHM"
  "$tools/sylva-treetops" "$out/ground.las" "$out/tops.csv" --json "$out/tops.json"
fi
if have sylva-treereg; then
  tops="$out/sim/trees.csv"
  [ -f "$out/tops.csv" ] && tops="$out/tops.csv"
  step "5a. tree-top graph registration of $(basename "$tops") to the true map, from an initial guess 2.9 m off"
  # initial guess: a (2, -2, 0.5) m shift -- the GNSS error of a consumer receiver; truth: identity
  cat > "$out/T0.txt" <<'T0'
1 0 0 2
0 1 0 -2
0 0 1 0.5
0 0 0 1
T0
  "$tools/sylva-treereg" "$tops" "$out/sim/trees.csv" --init "$out/T0.txt" --out "$out/T.txt" \
    --json "$out/treereg.json" || echo "(no registration: see $out/treereg.json)"
  [ -f "$out/T.txt" ] && { echo "estimated T (detected tops -> map):"; cat "$out/T.txt"; }
fi
if have sylva-compare && [ -f "$out/canopy.las" ]; then
  step "5b. the full ULS cloud vs its canopy surface (point-to-point: how far below it the dropped points lie)"
  "$tools/sylva-compare" --method p2p "$out/sim/uls.las" "$out/canopy.las" --json "$out/compare.json" \
    --svg "$out/compare.svg"
fi
if have sylva-align && [ -f "$out/canopy.las" ]; then
  step "6. hybrid bundle adjustment + ICP: image block -> ULS canopy surface (sylva-align)"
  "$tools/sylva-align" "$out/sim/block.xml" "$out/canopy.las" --out "$out/block_adjusted.xml" \
    --json "$out/align.json" --svg-convergence "$out/align_convergence.svg" \
    --svg-displacement "$out/align_displacement.svg"
elif ! have sylva-align; then
  step "6. sylva-align skipped: the ba component (libceres-dev, libpugixml-dev) is not built"
fi
printf '\n== done: reports in %s\n' "$out"

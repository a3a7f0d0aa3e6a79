#!/usr/bin/env bash
# LAZ decode benchmark: sylva (1 and 2 threads over chunks, streaming) vs laspy+lazrs
# (1 thread, and its chunk-parallel backend on 2 threads) on the same large LAZ
# files, made by sylva's encoder from real points (tiles of data/lidr_extdata/
# Megaplot.las, format 1, and data/pdal_testdata/autzen_trim.las, format 3).
#   tests/bench/run_laz.sh [COPIES=40] [REPEATS=3]
# Builds bench_laz in $BUILD (default build-bench) and uses $BUILD/pyenv for the peer
# (made by scripts/python_env.sh when missing). Files go to $DATA (default $BUILD).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
COPIES="${1:-40}"
REPEATS="${2:-3}"
BUILD="${BUILD:-$src/build-bench}"
DATA="${DATA:-$BUILD}"
SHARED="${SYLVA_DATA_DIR:-$src/../shared/data}"
cmake -S "$src" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSYLVA_BUILD_BENCH=ON >/dev/null
ninja -C "$BUILD" bench_laz >/dev/null
py="$BUILD/pyenv/bin/python"
[ -x "$py" ] || bash "$src/scripts/python_env.sh" "$BUILD/pyenv"
out="$DATA/bench_laz_results.jsonl"
: > "$out"
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$out"
for source in "$SHARED/lidr_extdata/Megaplot.las" "$SHARED/pdal_testdata/autzen_trim.las"; do
  file="$DATA/bench_laz_$(basename "$source" .las)_x${COPIES}.laz"
  "$BUILD/tests/bench/bench_laz" --make "$file" "$source" "$COPIES"
  echo "# $(basename "$file")" | tee -a "$out"
  "$BUILD/tests/bench/bench_laz" "$file" "$REPEATS" | tee -a "$out"
  if "$py" -c 'import laspy, lazrs' 2>/dev/null; then
    RAYON_NUM_THREADS=2 "$py" "$here/bench_laz_peers.py" "$file" "$REPEATS" | tee -a "$out"
  else
    echo "laspy/lazrs not available in $py: peer skipped" >&2
  fi
  rm -f "$file"
done
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$out"
python3 - "$out" <<'PY'
import json, sys
print("\n%-22s %-18s %12s %10s %10s" % ("tool", "op", "points", "seconds", "Mpts/s"))
for l in open(sys.argv[1]):
    if l.startswith("{"):
        r = json.loads(l)
        print("%-22s %-18s %12d %10.3f %10.2f" % (r["tool"], r["op"], r["points"], r["seconds"], r["mpts_per_s"]))
    else:
        print(l.rstrip())
PY

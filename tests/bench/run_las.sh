#!/usr/bin/env bash
# LAS I/O benchmark: sylva (write, read, chunked read) vs laspy, with dd/cat as the
# page-cache bandwidth references, on one >= 10M-point file. Prints one table.
#   tests/bench/run_las.sh [N_POINTS] [POINT_FORMAT]        (defaults 10000000, 1)
# Builds bench_las in $BUILD (default build-bench) and uses $BUILD/pyenv for laspy
# (made by scripts/python_env.sh when missing). The file goes to $DATA (default $BUILD).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
N="${1:-10000000}"
FMT="${2:-1}"
BUILD="${BUILD:-$src/build-bench}"
DATA="${DATA:-$BUILD}"
cmake -S "$src" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSYLVA_BUILD_BENCH=ON >/dev/null
ninja -C "$BUILD" bench_las >/dev/null
py="$BUILD/pyenv/bin/python"
[ -x "$py" ] || bash "$src/scripts/python_env.sh" "$BUILD/pyenv"
file="$DATA/bench_las_n${N}_f${FMT}.las"
out="$DATA/bench_las_results.jsonl"
"$BUILD/tests/bench/bench_las" "$file" "$N" "$FMT" | tee "$out"
if "$py" -c 'import laspy' 2>/dev/null; then
  "$py" "$here/bench_las_peers.py" "$file" | tee -a "$out"
else
  echo "laspy not available in $py: peer skipped" >&2
fi
rm -f "$file"
python3 - "$out" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.startswith("{")]
print("\n%-16s %-16s %12s %10s %10s %10s" % ("tool", "op", "points", "seconds", "Mpts/s", "MB/s"))
for r in rows:
    print("%-16s %-16s %12d %10.3f %10.2f %10.1f" % (r["tool"], r["op"], r["points"], r["seconds"], r["mpts_per_s"], r["mb_per_s"]))
PY

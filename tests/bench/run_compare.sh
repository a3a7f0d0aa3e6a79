#!/usr/bin/env bash
# Benchmark of sylva::compare against Open3D and py4dgeo, side by side.
#   tests/bench/run_compare.sh [N_POINTS] [THREADS]      (defaults 10000000, 2)
# Builds bench_compare in build-bench (or $BUILD), makes a venv with the peers in
# $BUILD/benchenv (pip: numpy open3d py4dgeo), generates the data once, then prints
# one table. p2p: N tested vs N reference points; M3C2: N/100 core points (N/10 for
# small runs); local surface and mesh: 1M tested vs 1M reference points.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
N="${1:-10000000}"
T="${2:-2}"
BUILD="${BUILD:-$src/build-bench}"
DATA="${DATA:-$BUILD/bench_compare_data}"
NR=1.0 CR=0.5 HL=3.0   # M3C2 normal radius, cylinder radius, half length (m)

cmake -S "$src" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSYLVA_BUILD_BENCH=ON >/dev/null
ninja -C "$BUILD" bench_compare >/dev/null
bench="$BUILD/tests/bench/bench_compare"
[ -x "$bench" ] || { echo "bench_compare not built (needs the cgal component)"; exit 1; }
# shellcheck source=benchenv.sh
. "$here/benchenv.sh"
bench_venv "$BUILD/benchenv" "numpy, open3d, py4dgeo" numpy open3d py4dgeo
py="$BUILD/benchenv/bin/python"

big="$DATA/n$N" small="$DATA/n1000000"
mkdir -p "$big" "$small"
cores=$(( N / 100 ))
[ -f "$big/tested.f64" ] || "$bench" gen "$big" "$N" "$N" "$cores"
[ -f "$small/tested.f64" ] || "$bench" gen "$small" 1000000 1000000 10000

out="$DATA/results_n$N.jsonl"
: > "$out"
uptime | tee "$DATA/load_n$N.txt"
"$bench" p2p "$big" "$T" | tee -a "$out"
OMP_NUM_THREADS="$T" "$py" "$here/bench_compare_peers.py" p2p "$big" "$T" 2>/dev/null | tee -a "$out"
"$bench" m3c2 "$big" "$T" $NR $CR $HL | tee -a "$out"
OMP_NUM_THREADS="$T" "$py" "$here/bench_compare_peers.py" m3c2 "$big" "$T" $NR $CR $HL 2>/dev/null | tee -a "$out"
"$bench" local "$small" "$T" 1000000 | tee -a "$out"
"$bench" mesh "$small" "$T" 1000000 | tee -a "$out"

"$py" - "$out" "$N" "$T" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip().startswith("{")]
print(f"\nsylva::compare benchmark, {sys.argv[2]} points, {sys.argv[3]} threads (wall and CPU seconds)")
print(f"{'method':8} {'implementation':24} {'points':>10} {'wall s':>9} {'cpu s':>9}  agreement with sylva")
for r in rows:
    who = r.get("peer", "sylva")
    n = r.get("points", r.get("cores", r.get("compared", "")))
    agree = "" if who == "sylva" else f"max |diff| {r['max_abs_diff']:.3g} m, median {r['median_abs_diff']:.3g} m over {r['compared']}"
    print(f"{r['method']:8} {who:24} {n:>10} {r['seconds']:>9.2f} {r['cpu_seconds']:>9.2f}  {agree}")
PY

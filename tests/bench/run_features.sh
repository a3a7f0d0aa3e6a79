#!/usr/bin/env bash
# Side-by-side benchmark of sylva's eigenfeatures against pgeof, small_gicp and
# Open3D (1M points, k = 20, 1 and 2 threads, the same points), and of classify::Svm
# against libsvm's svm-train / svm-predict (50k samples).
#   tests/bench/run_features.sh BUILD_DIR [POINTS]
#   env: BENCHENV (venv of the peers, default BUILD_DIR/benchenv), SKIP_SVM=1 (features only)
# BUILD_DIR: a build with -DSYLVA_BUILD_BENCH=ON (bench_features built); the peers
# run from BUILD_DIR/benchenv (made here with pip if missing). Prints a table of wall
# time, CPU time (user + sys) and peak resident memory per run. On a shared machine
# compare CPU times: wall times include waiting for the cores.
set -euo pipefail
build=${1:?usage: run_features.sh BUILD_DIR [POINTS]}
n=${2:-1000000}
here=$(cd "$(dirname "$0")" && pwd)
bench=$build/tests/bench/bench_features
venv=${BENCHENV:-$build/benchenv}
tmp=${TMPDIR:-/tmp}/sylva_bench_features
mkdir -p "$tmp"
# shellcheck source=benchenv.sh
. "$here/benchenv.sh"
bench_venv "$venv" "numpy, pgeof, small_gicp" numpy pgeof small-gicp open3d
py=$venv/bin/python
pts=$tmp/points_$n.bin
[ -f "$pts" ] || "$py" "$here/bench_features_peers.py" make "$pts" "$n" 1 >/dev/null

measure() {  # label, command...: prints "label wall cpu peak_mb"
  local label=$1
  shift
  local out
  out=$( { /usr/bin/time -f "TIME %e %U %S %M" "$@" >"$tmp/last.json"; } 2>&1 | grep '^TIME' | tail -1)
  read -r _ wall user sys kb <<<"$out"
  local inner icpu
  inner=$(grep -o '"seconds": [0-9.]*' "$tmp/last.json" | awk '{printf "%.3f", $2}' || true)
  icpu=$(grep -o '"cpu_seconds": [0-9.]*' "$tmp/last.json" | awk '{printf "%.3f", $2}' || true)
  printf "%-22s %9s %9s %8.2f %8.2f %9.0f\n" "$label" "${inner:-?}" "${icpu:-?}" "$wall" "$(echo "$user + $sys" | bc)" "$((kb / 1024))"
}

echo "eigenfeatures, $n points, k = 20 (best of 2 runs inside each process)"
# run_s / run_cpu_s: wall and CPU (all threads) seconds of the best timed run inside the
# process (search structure + kNN + features); wall_s / cpu_s: the whole process (2 runs,
# loading, Python start); peak_MB: the process's peak resident memory
printf "%-22s %9s %9s %8s %8s %9s\n" "implementation" "run_s" "run_cpu_s" "wall_s" "cpu_s" "peak_MB"
for t in 1 2; do
  measure "sylva (stream) ${t}t" "$bench" features "$pts" 20 "$t" 2 stream
  measure "sylva (table) ${t}t" "$bench" features "$pts" 20 "$t" 2 full
  for peer in pgeof small_gicp open3d; do
    measure "$peer ${t}t" "$py" "$here/bench_features_peers.py" "$peer" "$pts" 20 "$t" 2 || echo "$peer: failed"
  done
done
# PCL (libpcl-dev; bench_pcl is built when it is installed): k-NN covariance + eigen
# analysis per point (normal + surface variation only), 1 and 2 threads
if [ -x "$build/tests/bench/bench_pcl" ]; then
  /usr/bin/time -f "  (PCL process, both thread counts: peak %M KB)" "$build/tests/bench/bench_pcl" features "$pts" 20 --repeat 2 2>&1 | sed 's/^RESULT /  /'
else
  echo "PCL: bench_pcl not built (apt-get install libpcl-dev, then rebuild with -DSYLVA_BUILD_BENCH=ON)"
fi

[ "${SKIP_SVM:-0}" = 1 ] && exit 0
echo
echo "SVM (RBF, C = 1, gamma = 0.125), 50,000 samples x 8 features, 3 classes"
data=$tmp/svm50k.txt
[ -f "$data" ] || "$bench" svm-data "$data" 50000 1
/usr/bin/time -f "svm-train     wall %e s  cpu %U s" svm-train -q -c 1 -g 0.125 -m 100 "$data" "$tmp/svm.model"
/usr/bin/time -f "svm-predict   wall %e s  cpu %U s" svm-predict -q "$data" "$tmp/svm.model" "$tmp/svm.out" >/dev/null
/usr/bin/time -f "sylva Svm     wall %e s  cpu %U s (train + predict 1t + predict 2t)" "$bench" svm "$data" 1 0.125

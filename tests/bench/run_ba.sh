#!/usr/bin/env bash
# run_ba.sh BUILD_DIR [bench_ba args...]: the hybrid-BA scaling ladder of
# tests/bench/bench_ba_results.md (realistic track lengths, SPARSE_SCHUR, warm start),
# with the machine load before each size. Usage: tests/bench/run_ba.sh build [SIZES...]
set -euo pipefail
build=${1:?usage: run_ba.sh BUILD_DIR [bench_ba options]}
shift
args=("$@")
[ ${#args[@]} -eq 0 ] && args=(500 1000 2000 5000 --outer 3 --tie-density 0.6 --mean-views 4 --align-its 30 --iterative-above 100000)
uptime
/usr/bin/time -v "$build/tests/bench/bench_ba" "${args[@]}" 2> >(grep --line-buffered -E "bench_ba:|alignment:|final |far-off |outer |Maximum resident|Elapsed|User time|System time|Percent of CPU" >&2)
uptime

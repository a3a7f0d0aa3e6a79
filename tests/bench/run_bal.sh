#!/usr/bin/env bash
# Side by side: sylva's BAL / libmv solves (ba::solve_bal / ba::solve_libmv, Ceres
# SPARSE_SCHUR + LM, as run by tests/ba/test_solve_problem.cpp) and the independent
# solvers of tests/bench/bench_bal_scipy.py (scipy least_squares 'trf' with a sparse
# analytic Jacobian, and a Schur-complement LM written in numpy) on the same files.
#
# usage: tests/bench/run_bal.sh BUILD_DIR [PYTHON]
#   BUILD_DIR  a build with test_ba (the ba component), e.g. build-bacrit
#   PYTHON     a Python with numpy + scipy (default BUILD_DIR/pyenv/bin/python,
#              else build-lead/pyenv/bin/python)
# env: TRF_MAX_NFEV (default 30 for BAL: scipy's LSMR inner solver is slow on it),
#      SCHUR_MAX_IT (100), DATA (default ../shared/data next to the source tree).
# Prints initial / final cost (1/2 sum r^2, px^2), iterations, seconds for each.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
build="${1:?usage: run_bal.sh BUILD_DIR [PYTHON]}"
py="${2:-}"
if [[ -z "$py" ]]; then
  if [[ -x "$build/pyenv/bin/python" ]]; then py="$build/pyenv/bin/python"; else py="$src/build-lead/pyenv/bin/python"; fi
fi
data="${DATA:-$(cd "$src/../shared/data" 2>/dev/null && pwd || echo /work/shared/data)}"
bal="$data/ba_bal/problem-49-7776-pre.txt"
libmv="$data/ba_libmv/problem_01.txt"
"$py" -c "import scipy" 2>/dev/null || { echo "run_bal.sh: $py has no scipy (pip install scipy)"; exit 1; }

echo "== sylva (Ceres via ba::solve_bal / ba::solve_libmv; tests/ba/test_solve_problem.cpp) =="
t0=$(date +%s.%N)
"$build/tests/ba/test_ba" -tc="BAL problem-49-7776*,libmv problems*" 2>&1 | grep -E "MESSAGE|Status" | sed 's/^.*MESSAGE: /sylva: /'
echo "sylva wall (BAL twice + libmv 01-03): $(echo "$(date +%s.%N) - $t0" | bc) s"

echo "== independent: numpy Schur-complement LM (bench_bal_scipy.py --method schur-lm) =="
"$py" "$here/bench_bal_scipy.py" bal "$bal" --method schur-lm --max-nfev "${SCHUR_MAX_IT:-100}" --tol 1e-10
"$py" "$here/bench_bal_scipy.py" libmv "$libmv" --method schur-lm --max-nfev "${SCHUR_MAX_IT:-100}" --tol 1e-12

echo "== independent: scipy least_squares trf (bench_bal_scipy.py) =="
"$py" "$here/bench_bal_scipy.py" libmv "$libmv" --max-nfev 500
"$py" "$here/bench_bal_scipy.py" bal "$bal" --max-nfev "${TRF_MAX_NFEV:-30}"

# Sourced by the tests/bench/run_*.sh benchmarks (not run on its own).
# bench_venv VENV "MODULE[, MODULE...]" PIP_PACKAGE...
#   Makes the venv VENV (python3 -m venv) when it is missing, and pip-installs the
#   packages into it when any of the modules does not import — so a venv made by one
#   benchmark gets the peers of another added instead of being taken as complete.
#   A failed install is reported on stderr; the caller checks what it needs.
bench_venv() {
  local venv=$1 modules=$2
  shift 2
  if [ -x "$venv/bin/python" ] && "$venv/bin/python" -c "import $modules" 2>/dev/null; then return 0; fi
  echo "$(basename "$0"): preparing $venv (pip install $*)" >&2
  [ -x "$venv/bin/python" ] || python3 -m venv "$venv"
  "$venv/bin/pip" install -q "$@" >&2 || echo "$(basename "$0"): some of $* failed to install" >&2
}

#!/usr/bin/env bash
# Makes a Python virtual environment in $1 with the independent readers and peers
# the tests compare against (laspy + lazrs, numpy, pycolmap). Best effort: tests that
# need a package that could not be installed are skipped with the reason printed.
set -uo pipefail
venv=$1
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv" >&2 || { echo "python_env: cannot create a venv in $venv" >&2; exit 0; }
fi
"$venv/bin/python" -c 'import laspy, numpy' 2>/dev/null ||
  "$venv/bin/python" -m pip install -q 'laspy[lazrs]' numpy >&2 ||
  echo "python_env: pip install of laspy failed; tests using it will be skipped" >&2
# pycolmap: an independent reader of the COLMAP text models sylva writes (test_io)
"$venv/bin/python" -c 'import pycolmap' 2>/dev/null ||
  "$venv/bin/python" -m pip install -q pycolmap >&2 ||
  echo "python_env: pip install of pycolmap failed; the COLMAP cross-check will be skipped" >&2
exit 0

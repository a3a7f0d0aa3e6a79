#!/usr/bin/env bash
# Install what is missing, build in Release, run the whole test suite through CTest.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/setup.sh
bash scripts/python_env.sh "$SYLVA_BUILD_DIR/pyenv"
cd "$SYLVA_BUILD_DIR"
ctest --output-on-failure -j "$(nproc 2>/dev/null || echo 2)" ${SYLVA_CTEST_ARGS:-}

#!/usr/bin/env bash
# Quick start: install what is missing, build in Release, run the main job on
# bundled / simulated sample data.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/setup.sh
bash scripts/main_job.sh "$SYLVA_BUILD_DIR"

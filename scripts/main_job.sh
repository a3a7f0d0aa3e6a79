#!/usr/bin/env bash
# The main job on sample data: grows with the library (see README "Quick start").
set -euo pipefail
build=${1:-build}
cd "$(dirname "${BASH_SOURCE[0]}")/.."
out="$build/quickstart"
mkdir -p "$out"
echo "== sylva quick start: output in $out"
ls "$build/tools" 2>/dev/null | grep '^sylva-' || true

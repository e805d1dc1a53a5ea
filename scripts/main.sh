#!/usr/bin/env bash
# The main job. Install what is missing, build the host preset, run it.
# Usage: bash scripts/main.sh [output-dir]   (default: out/main)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/deps.sh
vmnav_install_debs
out=${1:-out/main}
cmake --preset host
cmake --build --preset host
mkdir -p "$out"
build/host/bin/vmnav-geometry-demo | tee "$out/geometry-demo.txt"
echo "[vmnav] main job done; output in $out/"

#!/usr/bin/env bash
# The whole test suite: install what is missing, configure + build the host preset, run ctest.
# Usage: bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/deps.sh
vmnav_install_debs
start=$(date +%s)
cmake --preset host
cmake --build --preset host
ctest --preset host
echo "[vmnav] test suite finished in $(( $(date +%s) - start )) s"

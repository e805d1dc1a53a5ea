#!/usr/bin/env bash
# The whole test suite: install what is missing, build the presets cortex-m7 and aarch64 (the
# cross images) and host, then run ctest (which runs the images under QEMU, tests/cross/).
# Usage: bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/deps.sh
vmnav_install_debs
start=$(date +%s)
cmake --preset cortex-m7
cmake --build --preset cortex-m7
cmake --preset aarch64
cmake --build --preset aarch64
cmake --preset host
cmake --build --preset host
ctest --preset host
echo "[vmnav] test suite finished in $(( $(date +%s) - start )) s"

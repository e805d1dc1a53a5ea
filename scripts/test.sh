#!/usr/bin/env bash
# The whole test suite: install what is missing, build the presets cortex-m7 and aarch64 (the
# cross images) and host, then run ctest (which runs the images under QEMU, tests/cross/); then
# the presets sanitize (the host suite under ASan + UBSan) and fuzz (the libFuzzer targets).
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
vmnav_install_debs libbenchmark-dev libopencv-dev libvisp-core-dev libvisp-vision-dev libvisp-visual-features-dev libvisp-vs-dev valgrind  # bench preset (issue 8): built here, run by scripts/bench.sh
cmake --preset bench
cmake --build --preset bench
# Instrumented (issue 7, docs/sanitizers-and-fuzzing.md): the host suite under ASan + UBSan
# (clang, preset sanitize), then each libFuzzer target for a bounded time (preset fuzz).
step=$(date +%s)
cmake --preset sanitize
cmake --build --preset sanitize
echo "[vmnav] sanitize build: $(( $(date +%s) - step )) s"
step=$(date +%s)
ctest --preset sanitize
echo "[vmnav] sanitize tests: $(( $(date +%s) - step )) s"
step=$(date +%s)
cmake --preset fuzz
cmake --build --preset fuzz
echo "[vmnav] fuzz build: $(( $(date +%s) - step )) s"
step=$(date +%s)
ctest --preset fuzz
echo "[vmnav] fuzz tests: $(( $(date +%s) - step )) s"
echo "[vmnav] test suite finished in $(( $(date +%s) - start )) s"

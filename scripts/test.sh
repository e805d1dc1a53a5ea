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
# ctest with its output kept: the tests it skipped (exit 77, GTEST_SKIP) are listed at the end,
# and with VMNAV_FAIL_ON_SKIP=1 (.ci/run: a machine of the README's kind, where this script
# installs every tool) they fail the run: there a skip means something is missing.
skipped=""
run_ctest() {
  local log
  log=$(mktemp)
  ctest --preset "$1" 2>&1 | tee "$log"
  skipped+=$(grep -E '\(Skipped\)' "$log" | sed "s/^[[:space:]]*/[$1] /" || true)
  skipped+=$'\n'
  rm -f "$log"
}
cmake --preset cortex-m7
cmake --build --preset cortex-m7
cmake --preset aarch64
cmake --build --preset aarch64
cmake --preset host
cmake --build --preset host
run_ctest host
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
run_ctest sanitize
echo "[vmnav] sanitize tests: $(( $(date +%s) - step )) s"
step=$(date +%s)
cmake --preset fuzz
cmake --build --preset fuzz
echo "[vmnav] fuzz build: $(( $(date +%s) - step )) s"
step=$(date +%s)
run_ctest fuzz
echo "[vmnav] fuzz tests: $(( $(date +%s) - step )) s"
echo "[vmnav] test suite finished in $(( $(date +%s) - start )) s"
if [ -n "${skipped//[$'\n']/}" ]; then
  echo "[vmnav] skipped tests:"
  printf '%s' "$skipped" | grep -v '^$'
  if [ "${VMNAV_FAIL_ON_SKIP:-0}" = 1 ]; then
    echo "[vmnav] VMNAV_FAIL_ON_SKIP=1: a skipped test is a failure on this machine"
    exit 1
  fi
else
  echo "[vmnav] no test skipped"
fi

#!/usr/bin/env bash
# The vmnav-fw tests of tests/hal/test_hal_vcan.cpp on vcan0 with the static aarch64
# vmnav-fw under qemu-aarch64 (VMNAV_FW_CMD, tests/hal/fw_command.hpp), in the place
# scripts/vcan_run.sh provides (native vcan0, else user-mode Linux). In the same place the
# closed loop of experiment 1 then runs once more with the native vmnav-fw: both firmware
# builds must converge the same way, i.e. the same camera ticks, the same applied commands
# (hash of their bits) and the same final pose error to the bit.
# Usage: aarch64_vcan.sh TEST_HAL_VCAN AARCH64_BIN SOURCE_DIR GTEST_FILTER (it must include
#        VmnavFw.ClosedLoopExp1OverTheBusConverges)
# Exit: the tests' status; 77 (skip, reason printed) when qemu-aarch64, the aarch64
# vmnav-fw or a vcan0 (native or user-mode Linux) is missing.
set -uo pipefail
if [ "${1:-}" = "--guest" ]; then
  # Where vcan0 exists (run by scripts/vcan_run.sh).
  shift
  test=$1; fw_cmd=$2; filter=$3
  log=$(mktemp -d /tmp/vmnav-aarch64-vcan.XXXXXX)
  t0=$(date +%s)
  VMNAV_FW_CMD="$fw_cmd" "$test" --gtest_filter="$filter" 2>&1 | tee "$log/aarch64.txt"
  rc=${PIPESTATUS[0]}
  t1=$(date +%s)
  env -u VMNAV_FW_CMD "$test" --gtest_filter=VmnavFw.ClosedLoopExp1OverTheBusConverges 2>&1 | tee "$log/native.txt"
  native_rc=${PIPESTATUS[0]}
  t2=$(date +%s)
  a=$(grep -h '^exp1 closed loop exact:' "$log/aarch64.txt")
  n=$(grep -h '^exp1 closed loop exact:' "$log/native.txt")
  echo "aarch64 vmnav-fw (qemu-aarch64), $filter: $((t1 - t0)) s; native vmnav-fw closed loop: $((t2 - t1)) s"
  echo "aarch64: ${a:-no closed-loop result}"
  echo "native:  ${n:-no closed-loop result}"
  rm -rf "$log"
  [ "$rc" -eq 0 ] || { echo "FAIL: the VmnavFw tests failed with the aarch64 vmnav-fw"; exit "$rc"; }
  [ "$native_rc" -eq 0 ] || { echo "FAIL: the closed loop failed with the native vmnav-fw"; exit 1; }
  [ -n "$a" ] && [ "$a" = "$n" ] || { echo "FAIL: the aarch64 and the native firmware converge differently"; exit 1; }
  echo "aarch64_vcan: the aarch64 vmnav-fw converges exactly as the native one"
  exit 0
fi

test=$1; bin=$2; src=$3; filter=$4
source "$src/tests/cross/aarch64_common.sh"
require_aarch64 "$bin" vmnav-fw
[ -x "$test" ] || { echo "FAIL: no $test"; exit 1; }
exec bash "$src/scripts/vcan_run.sh" bash "$src/tests/cross/aarch64_vcan.sh" --guest "$test" \
  "$qemu $bin/vmnav-fw" "$filter"

#!/usr/bin/env bash
# tests/hal/test_hal_fw.cpp (vmnav-fw as a program: exit codes, statistics, SIGUSR1 and
# SIGTERM through qemu-user's signal forwarding) with the static aarch64 vmnav-fw under
# qemu-aarch64. Usage: aarch64_fw_cli.sh TEST_HAL_FW AARCH64_BIN SOURCE_DIR
# Exit: the test's status; 77 (skip, reason printed) when qemu-aarch64 or vmnav-fw is missing.
set -euo pipefail
test=$1; bin=$2; src=$3
source "$src/tests/cross/aarch64_common.sh"
require_aarch64 "$bin" vmnav-fw
export VMNAV_FW_CMD="$qemu $bin/vmnav-fw"
exec "$test"

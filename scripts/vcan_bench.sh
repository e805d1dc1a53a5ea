#!/usr/bin/env bash
# Tick statistics of vmnav-fw at 1 kHz next to cyclictest run the same way (SCHED_FIFO 80,
# mlockall, 1 ms interval, same number of loops), on vcan0 or on the null port.
# Usage: scripts/vcan_bench.sh BUILD_DIR [TICKS] [CAN]      (CAN: vcan0 (default) or null)
#   on a machine without CAN:  scripts/vcan_run.sh scripts/vcan_bench.sh build/host
#   without any CAN at all:    scripts/vcan_bench.sh build/host 10000 null
# Needs the test inputs written by test_hal_navigation (BenchmarkInputs.*) in
# BUILD_DIR/tests/hal/, and rt-tests (cyclictest) for the comparison.
set -euo pipefail
build="${1:?usage: $0 BUILD_DIR [TICKS] [CAN]}"
ticks="${2:-10000}"
can="${3:-vcan0}"
inputs="$build/tests/hal"
if [ ! -f "$inputs/exp1.path" ] || [ ! -f "$inputs/exp1_initial.features" ]; then
  echo "missing $inputs/exp1.path or exp1_initial.features: run $build/bin/test_hal_navigation first" >&2
  exit 2
fi
echo "== vmnav-fw: 1 kHz, $ticks ticks, navigator stepped every tick on exp1's initial frame, --can $can"
"$build/bin/vmnav-fw" --can "$can" --rate 1000 --ticks "$ticks" --path "$inputs/exp1.path" \
  --features "repeat:$inputs/exp1_initial.features" --rt-priority 80 --mlock --quiet 2>&1
if command -v cyclictest >/dev/null 2>&1; then
  echo "== cyclictest -m -p 80 -i 1000 -l $ticks (latency = wake-up time - release time)"
  cyclictest -m -p 80 -i 1000 -l "$ticks" -q 2>&1 | tail -n 1
else
  echo "== cyclictest not installed (apt-get install rt-tests): no comparison"
fi

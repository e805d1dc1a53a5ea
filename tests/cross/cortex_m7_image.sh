#!/usr/bin/env bash
# The Cortex-M7 image under QEMU (issue 6): golden replay bit-identical to the host, and the
# image's budgets. Records experiments 1 and 3 with the host vmnav-sim, replays each with the
# host vmnav-replay and with vmnav-replay-m7.elf in qemu-system-arm (mps2-an500, -icount
# shift=0: one instruction = 1 ns of virtual time, so the SysTick counts instructions), and
# requires:
#   - both print MATCH with the same run hash (and a corrupted recording is caught: MISMATCH,
#     exit 1, the first differing tick named);
#   - flash (text + rodata + data image) <= 256 KiB, RAM (data + bss + stack) <= 128 KiB,
#     stack high-water <= 16 KiB, no libm member in the link map;
#   - the worst tick <= 8 640 000 instructions: the experiments' 25 Hz camera period on a
#     216 MHz Cortex-M7 at one instruction a cycle;
#   - the board's tick source never steps back across a 24-bit wrap, and the fixed-rate
#     executive on it runs 50 ticks at 100 Hz without an overrun.
# Writes the figures to WORK_DIR/figures.txt. Exit 77 (skip) when the image or QEMU is missing.
# Usage: cortex_m7_image.sh VMNAV_SIM VMNAV_REPLAY M7_BIN_DIR SOURCE_DIR WORK_DIR
set -euo pipefail
sim=$1; host_replay=$2; m7=$3; src=$4; work=$5
elf="$m7/vmnav-replay-m7.elf"
if [ ! -f "$elf" ]; then
  echo "SKIP: $elf not built (cmake --preset cortex-m7 && cmake --build --preset cortex-m7)"; exit 77
fi
for t in qemu-system-arm arm-none-eabi-size; do
  command -v $t > /dev/null || { echo "SKIP: $t missing (apt-get install qemu-system-arm gcc-arm-none-eabi)"; exit 77; }
done
rm -rf "$work" && mkdir -p "$work"
fig="$work/figures.txt"
: > "$fig"

run_m7() {  # FILE OUT [clock-check] -> the image's exit status
  local rc=0 extra=""
  [ $# -ge 3 ] && extra=",arg=$3"
  timeout 900 qemu-system-arm -M mps2-an500 -nographic -monitor none -serial none -icount shift=0 \
    -kernel "$elf" -semihosting-config "enable=on,target=native,arg=vmnav-replay-m7,arg=$1$extra" \
    < /dev/null > "$2" 2>&1 || rc=$?
  cat "$2"
  return $rc
}

worst_all=0; stack_all=0
for e in exp1_object_5dof exp3_corridor_2dof; do
  "$sim" --scenario "$src/scenarios/$e.json" --out "$work/run-$e" --from-path --quiet --no-plots \
         --record "$work/$e.vmrp"
  "$host_replay" "$work/$e.vmrp" | tee "$work/host-$e.txt"
  grep -qx "vmnav-replay: MATCH" "$work/host-$e.txt"
  start=$(date +%s)
  check=(); [ "$e" = exp1_object_5dof ] && check=(clock-check)  # the wrap test: once (~700 M instructions)
  run_m7 "$work/$e.vmrp" "$work/m7-$e.txt" "${check[@]}" || { echo "FAIL: the M7 image exited with $? on $e"; exit 1; }
  grep -qx "vmnav-replay-m7: MATCH" "$work/m7-$e.txt" || { echo "FAIL: no MATCH on $e"; exit 1; }
  h_host=$(grep -o 'run hash [0-9a-f]*' "$work/host-$e.txt")
  h_m7=$(grep -o 'run hash [0-9a-f]*' "$work/m7-$e.txt")
  [ "$h_host" = "$h_m7" ] || { echo "FAIL: $e host $h_host vs M7 $h_m7"; exit 1; }
  worst=$(sed -n 's/.*worst tick [0-9]*: [0-9]* counts = \([0-9]*\) instructions.*/\1/p' "$work/m7-$e.txt")
  mean=$(sed -n 's/.* mean \([0-9]*\) instructions a tick.*/\1/p' "$work/m7-$e.txt")
  stack=$(sed -n 's/.*stack high-water \([0-9]*\) of.*/\1/p' "$work/m7-$e.txt")
  [ -n "$worst" ] && [ -n "$stack" ] || { echo "FAIL: figures missing from the M7 output"; exit 1; }
  [ "$worst" -gt "$worst_all" ] && worst_all=$worst
  [ "$stack" -gt "$stack_all" ] && stack_all=$stack
  echo "$e: host and cortex-m7 $h_host; worst tick $worst instructions, mean $mean; stack $stack B; qemu $(( $(date +%s) - start )) s" | tee -a "$fig"
  # The board's fixed-rate loop (hal::PeriodicExecutive on SysTick, 100 Hz, 50 ticks) ran clean.
  grep -q "executive at 100 Hz on SysTick: tick limit reached, 50 ticks, 0 overruns" "$work/m7-$e.txt" ||
    { echo "FAIL: the executive on the board did not run 50 ticks without overrun"; exit 1; }
  # ... stepping the whole navigator (a fault tick would be cheap and prove nothing).
  grep -Eq "executive at 100 Hz on SysTick: .*navigator state (navigating|final-servo)" "$work/m7-$e.txt" ||
    { echo "FAIL: the navigator was not navigating in the board's loop"; exit 1; }
  grep "executive" "$work/m7-$e.txt" | sed "s/^vmnav-replay-m7: /$e: /" >> "$fig"
done
grep -q "tick source read across a 24-bit wrap: 0 backward steps" "$work/m7-exp1_object_5dof.txt" ||
  { echo "FAIL: the SysTick clock went backwards across a wrap"; exit 1; }

# A recording with one coordinate of tick 500 changed by one ulp: the M7 replay must say where.
python3 - "$work/exp1_object_5dof.vmrp" "$work/bad.vmrp" <<'PY'
import struct, sys
b = bytearray(open(sys.argv[1], 'rb').read())
setup = struct.unpack_from('<I', b, 8)[0]
at = 16 + setup
for _ in range(500):
    at += 4 + struct.unpack_from('<I', b, at)[0]
u_at = at + 4 + 8 + 4 + 4  # length, t, count, first point's id
(u,) = struct.unpack_from('<d', b, u_at)
struct.pack_into('<Q', b, u_at, struct.unpack('<Q', struct.pack('<d', u))[0] + 1)
open(sys.argv[2], 'wb').write(b)
PY
rc=0; run_m7 "$work/bad.vmrp" "$work/m7-bad.txt" || rc=$?
[ "$rc" -eq 1 ] || { echo "FAIL: a changed input gave exit $rc, expected 1 (mismatch)"; exit 1; }
first=$(sed -n 's/.*MISMATCH: [0-9]* ticks differ, first at tick \([0-9]*\).*/\1/p' "$work/m7-bad.txt")
[ -n "$first" ] && [ "$first" -ge 500 ] || { echo "FAIL: first differing tick '$first', expected >= 500"; exit 1; }
echo "one ulp changed at tick 500: the M7 replay reports the first differing tick $first" | tee -a "$fig"

# Budgets of the image (the linker script's regions enforce them too; this reports them).
read -r flash ram bss data stackres < <(arm-none-eabi-size -A "$elf" | awk '
  $1==".isr_vector"||$1==".text"||$1==".rodata"||$1==".ARM.exidx"||$1==".ARM.extab"||$1==".init_array" {f+=$2}
  $1==".data" {f+=$2; d=$2} $1==".bss" {b=$2} $1==".stack" {s=$2}
  END {print f, d+b+s, b, d, s}')
echo "flash (text + rodata + data image) $flash B of 262144; RAM $ram B of 131072 (data $data + bss $bss + stack $stackres); stack high-water $stack_all B of 16384; worst tick $worst_all instructions of 8640000" | tee -a "$fig"
[ "$flash" -le 262144 ] || { echo "FAIL: flash over budget"; exit 1; }
[ "$ram" -le 131072 ] || { echo "FAIL: RAM over budget"; exit 1; }
[ "$stack_all" -le 16384 ] || { echo "FAIL: stack over budget"; exit 1; }
[ "$worst_all" -le 8640000 ] || { echo "FAIL: worst tick over budget"; exit 1; }
if grep -q 'libm\.a(' "$elf.map"; then
  echo "FAIL: the image links libm members (results would differ between targets):"
  grep -o 'libm\.a([^)]*)' "$elf.map" | sort -u; exit 1
fi
# The deepest single frames (-fstack-usage), for the reader: the high-water mark is the proof.
su_dir="$(dirname "$m7")"
echo "largest stack frames (-fstack-usage):" | tee -a "$fig"
find "$su_dir" -name '*.su' -exec cat {} + | sort -t$'\t' -k2 -n -r > "$work/stack-usage.txt"
head -n 5 "$work/stack-usage.txt" | tee -a "$fig"  # (head on the pipe would SIGPIPE sort: pipefail)
echo "cortex_m7_image: MATCH on exp1 and exp3, within every budget"

#!/usr/bin/env bash
# Golden replay on aarch64 (issue 6): records experiment 1 and experiment 3 with the host
# build's vmnav-sim, replays both with the host vmnav-replay and with the static aarch64
# vmnav-replay under qemu-aarch64: both must reproduce every tick's output bits (MATCH) and
# give the same run hash. A recording with one tick hash flipped must be a MISMATCH on
# aarch64 too (the emulated replay really compares). Fresh recordings every run: the hashes
# change whenever the core does.
# Usage: aarch64_replay.sh VMNAV_SIM VMNAV_REPLAY AARCH64_BIN SOURCE_DIR WORK_DIR
# Exit 77 (skip) when qemu-aarch64 or the aarch64 programs are missing.
set -euo pipefail
sim=$1; host_replay=$2; bin=$3; src=$4; work=$5
source "$src/tests/cross/aarch64_common.sh"
require_aarch64 "$bin" vmnav-replay vmnav-fw

rm -rf "$work" && mkdir -p "$work"
# One replay: prints its output, requires exit 0 and the MATCH line ("MISMATCH" contains
# "MATCH": match the whole line), leaves the run hash in $hash.
replay() {
  local out=$1; shift
  local rc=0
  "$@" > "$out" 2>&1 || rc=$?
  cat "$out"
  [ "$rc" -eq 0 ] && grep -qx 'vmnav-replay: MATCH' "$out" || { echo "FAIL: $* did not match (exit $rc)"; exit 1; }
  hash=$(grep -o 'run hash [0-9a-f]*' "$out" | cut -d' ' -f3)
}
summary=()
for e in exp1_object_5dof exp3_corridor_2dof; do
  "$sim" --scenario "$src/scenarios/$e.json" --out "$work/run-$e" --from-path --quiet --no-plots \
         --record "$work/$e.vmrp"
  t0=$(date +%s%N)
  replay "$work/host-$e.txt" "$host_replay" "$work/$e.vmrp"
  host_hash=$hash
  t1=$(date +%s%N)
  replay "$work/aarch64-$e.txt" "$qemu" "$bin/vmnav-replay" "$work/$e.vmrp"
  t2=$(date +%s%N)
  [ "$hash" = "$host_hash" ] || { echo "FAIL: $e: aarch64 run hash $hash != host $host_hash"; exit 1; }
  summary+=("$e: run hash host $host_hash ($(( (t1 - t0) / 1000000 )) ms), aarch64 $hash ($(( (t2 - t1) / 1000000 )) ms under qemu)")
done

# Negative control: the last tick's recorded hash (the 8 bytes before the 8-byte trailer)
# with one bit flipped.
bad="$work/exp1-flipped.vmrp"
cp "$work/exp1_object_5dof.vmrp" "$bad"
off=$(( $(stat -c %s "$bad") - 16 ))
byte=$(od -An -tu1 -j "$off" -N1 "$bad" | tr -d ' ')
printf "\\x$(printf %02x $((byte ^ 1)))" | dd of="$bad" bs=1 seek="$off" conv=notrunc status=none
rc=0
"$qemu" "$bin/vmnav-replay" "$bad" > "$work/aarch64-flipped.txt" 2>&1 || rc=$?
cat "$work/aarch64-flipped.txt"
[ "$rc" -eq 1 ] && grep -q 'MISMATCH: 1 ticks differ' "$work/aarch64-flipped.txt" ||
  { echo "FAIL: a flipped tick hash was not reported as one mismatch by the aarch64 replay (exit $rc)"; exit 1; }

printf '%s\n' "${summary[@]}"
echo "aarch64_replay: the aarch64 build (qemu-aarch64) reproduces both recordings bit for bit"

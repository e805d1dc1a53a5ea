#!/usr/bin/env bash
# Golden replay across compilers and optimization levels (issue 6): records experiment 1 and
# experiment 3 with the host build's vmnav-sim, then builds vmnav-replay standalone with g++
# and clang++ at -O0 and -O2 and replays both recordings with each: every build must
# reproduce every tick's output bits (it prints MATCH and the run hash, or the first differing
# tick). Usage: cross_compiler_replay.sh VMNAV_SIM VMNAV_REPLAY SOURCE_DIR WORK_DIR
set -euo pipefail
sim=$1; host_replay=$2; src=$3; work=$4
rm -rf "$work" && mkdir -p "$work"
for e in exp1_object_5dof exp3_corridor_2dof; do
  "$sim" --scenario "$src/scenarios/$e.json" --out "$work/run-$e" --from-path --quiet --no-plots \
         --record "$work/$e.vmrp"
  "$host_replay" "$work/$e.vmrp" | tee "$work/host-$e.txt"
  grep -qx "vmnav-replay: MATCH" "$work/host-$e.txt"
done
hashes=()
for cxx in g++ clang++; do
  command -v "$cxx" > /dev/null || { echo "missing $cxx (apt-get install clang / g++)"; exit 1; }
  for opt in -O0 -O2; do
    b="$work/build-$cxx$opt"
    cmake -S "$src/toolchain/replay" -B "$b" -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=None \
          -DCMAKE_CXX_FLAGS="$opt" > "$b.log" 2>&1 || { cat "$b.log"; exit 1; }
    cmake --build "$b" -j2 >> "$b.log" 2>&1 || { tail -40 "$b.log"; exit 1; }
    for e in exp1_object_5dof exp3_corridor_2dof; do
      "$b/vmnav-replay" "$work/$e.vmrp" | tee "$work/$cxx$opt-$e.txt"
      grep -qx "vmnav-replay: MATCH" "$work/$cxx$opt-$e.txt"
      hashes+=("$cxx $opt $e $(grep -o 'run hash [0-9a-f]*' "$work/$cxx$opt-$e.txt")")
    done
  done
done
printf '%s\n' "${hashes[@]}"
echo "cross_compiler_replay: every build matches the recording"

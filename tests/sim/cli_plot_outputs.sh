#!/usr/bin/env bash
# vmnav-sim's outputs are all written or the run fails: a summary or CSV that cannot be written,
# a plot that is not made (gnuplot failing) is an error, and no PNG of an earlier run survives.
# The scenario name and the output path reach gnuplot quoted and no shell: a name with an
# apostrophe plots, an injected gnuplot command does not run.
# Usage: cli_plot_outputs.sh VMNAV_SIM SCENARIO_DIR WORK_DIR
set -euo pipefail
sim=$1; scenarios=$2; work=$3
rm -rf "$work" && mkdir -p "$work"
pngs="trajectory.png translation.png thetau.png velocity.png"
fail() { echo "cli_plot_outputs: $*"; exit 1; }
# expect RC LOG: the last command's exit status was RC
expect() { [ "$rc" -eq "$1" ] || { cat "$2"; fail "expected exit $1, got $rc"; }; }

# 1. An apostrophe and a gnuplot command in the name, an apostrophe in the output path.
python3 - "$scenarios/exp1_object_5dof.json" "$work/named.json" "$work/PWNED" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
j["name"] = "o'brien x'; system('touch " + sys.argv[3] + "'); print '"
json.dump(j, open(sys.argv[2], "w"))
PY
out="$work/it's out"
rc=0; "$sim" --scenario "$work/named.json" --out "$out" --from-path --quiet > "$work/named.txt" 2>&1 || rc=$?
expect 0 "$work/named.txt"
[ ! -e "$work/PWNED" ] || fail "the gnuplot command in the scenario name ran"
for p in $pngs; do [ -s "$out/$p" ] || fail "$p not plotted"; done

# 2. gnuplot failing: an error, and the PNGs of the run above are gone.
mkdir -p "$work/fakebin"
printf '#!/bin/sh\nexit 1\n' > "$work/fakebin/gnuplot"
chmod +x "$work/fakebin/gnuplot"
rc=0; PATH="$work/fakebin:$PATH" "$sim" --scenario "$work/named.json" --out "$out" --from-path --quiet \
  > "$work/fail.txt" 2>&1 || rc=$?
expect 3 "$work/fail.txt"
grep -q "gnuplot failed" "$work/fail.txt" || { cat "$work/fail.txt"; fail "no message about gnuplot"; }
for p in $pngs; do [ ! -e "$out/$p" ] || fail "a stale $p survived the failed plot"; done
[ -s "$out/summary.json" ] || fail "no summary.json"
# --no-plots does not run gnuplot at all.
rc=0; PATH="$work/fakebin:$PATH" "$sim" --scenario "$work/named.json" --out "$out" --from-path --quiet \
  --no-plots > "$work/noplots.txt" 2>&1 || rc=$?
expect 0 "$work/noplots.txt"

# 3. A summary.json that cannot be written (a directory in the way), a CSV on a full disk.
mkdir -p "$work/dir_in_way/summary.json"
rc=0; "$sim" --scenario "$scenarios/exp1_object_5dof.json" --out "$work/dir_in_way" --from-path --quiet \
  --no-plots > "$work/dir.txt" 2>&1 || rc=$?
expect 3 "$work/dir.txt"
grep -q "summary.json" "$work/dir.txt" || fail "the message does not name summary.json"
if [ -e /dev/full ]; then
  mkdir -p "$work/full" && ln -s /dev/full "$work/full/trajectory.csv"
  rc=0; "$sim" --scenario "$scenarios/exp1_object_5dof.json" --out "$work/full" --from-path --quiet \
    --no-plots > "$work/full.txt" 2>&1 || rc=$?
  expect 3 "$work/full.txt"
  grep -q "trajectory.csv" "$work/full.txt" || fail "the message does not name trajectory.csv"
fi

# 4. neato failing: the memory graph is an error too, and no PNG is left.
printf '#!/bin/sh\nexit 1\n' > "$work/fakebin/neato"
chmod +x "$work/fakebin/neato"
echo stale > "$work/graph.png"
rc=0; PATH="$work/fakebin:$PATH" "$sim" memory build --scenario "$scenarios/exp1_object_5dof.json" \
  --out "$work/exp1.vmm" --png "$work/graph.png" > "$work/neato.txt" 2>&1 || rc=$?
expect 3 "$work/neato.txt"
grep -q "neato" "$work/neato.txt" || fail "no message about neato"
[ ! -e "$work/graph.png" ] || fail "a stale graph.png survived"
echo "cli_plot_outputs: ok"

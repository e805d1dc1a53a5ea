#!/usr/bin/env bash
# The vmnav-sim memory commands end to end: build a memory file (and its graph picture),
# inspect it, plan from the scenario's initial view, run from the file; a truncated file is
# refused with exit status 1. Usage: cli_memory.sh VMNAV_SIM SCENARIO_DIR WORK_DIR
set -euo pipefail
sim=$1; scenarios=$2; work=$3
rm -rf "$work" && mkdir -p "$work"
sc="$scenarios/exp1_object_5dof.json"
"$sim" memory build --scenario "$sc" --out "$work/exp1.vmm" --png "$work/graph.png" | tee "$work/build.txt"
grep -q "45 images" "$work/build.txt"
"$sim" memory inspect "$work/exp1.vmm" > "$work/inspect.txt"
grep -q "edges" "$work/inspect.txt"
"$sim" memory plan --memory "$work/exp1.vmm" --scenario "$sc" --png "$work/plan.png" | tee "$work/plan.txt"
grep -q "plan: ok" "$work/plan.txt"
head -c 1000 "$work/exp1.vmm" > "$work/truncated.vmm"
rc=0; "$sim" memory inspect "$work/truncated.vmm" > "$work/truncated.txt" || rc=$?
# One check a line: under set -e only the last command of an && list stops the script.
[ "$rc" -eq 1 ] || { echo "cli_memory: inspect of a truncated file exited $rc, not 1"; exit 1; }
grep -q "refused" "$work/truncated.txt" || { echo "cli_memory: inspect did not say refused"; exit 1; }
rc=0; "$sim" --scenario "$sc" --memory "$work/truncated.vmm" --out "$work/run-bad" --quiet 2> "$work/run-bad.txt" || rc=$?
[ "$rc" -eq 1 ] || { echo "cli_memory: a run from a truncated file exited $rc, not 1"; exit 1; }
grep -q "refused" "$work/run-bad.txt" || { echo "cli_memory: the run did not say refused"; exit 1; }
[ ! -e "$work/run-bad/summary.json" ] || { echo "cli_memory: a refused run wrote a summary"; exit 1; }
"$sim" --scenario "$sc" --memory "$work/exp1.vmm" --out "$work/run" --quiet --no-plots
grep -q '"converged": true' "$work/run/summary.json"
if command -v neato > /dev/null; then
  [ -s "$work/graph.png" ] || { echo "cli_memory: no graph.png"; exit 1; }
  [ -s "$work/plan.png" ] || { echo "cli_memory: no plan.png"; exit 1; }
fi
echo "cli_memory: ok"

#!/usr/bin/env bash
# vmnav-sim --record refuses what it cannot record faithfully: a scenario with "faults" runs
# through the HAL path, so its recording would hold the receiver's side and never replay
# (it used to be written with exit 0, then vmnav-replay found 1163 of 1164 ticks different).
# Usage: cli_record_refusals.sh VMNAV_SIM SCENARIO_DIR WORK_DIR
set -euo pipefail
sim=$1; scenarios=$2; work=$3
rm -rf "$work" && mkdir -p "$work"
python3 - "$scenarios/exp1_object_5dof.json" "$work/exp1_faults.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
j["faults"] = {"feature_source": [{"type": "off", "start_s": 2, "duration_s": 1}]}
json.dump(j, open(sys.argv[2], "w"))
PY
rc=0
"$sim" --scenario "$work/exp1_faults.json" --out "$work/run" --from-path --quiet --no-plots \
       --record "$work/faults.vmrp" > "$work/out.txt" 2>&1 || rc=$?
cat "$work/out.txt"
[ "$rc" -eq 2 ] || { echo "expected exit 2 (command line), got $rc"; exit 1; }
grep -q 'has "faults"' "$work/out.txt"
[ ! -e "$work/faults.vmrp" ] || { echo "a recording was written"; exit 1; }
echo "cli_record_refusals: ok"

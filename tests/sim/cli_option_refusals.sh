#!/usr/bin/env bash
# vmnav-sim refuses (exit 2, a message saying why) what it would otherwise ignore or misread:
# --max-iterations out of 1..INT_MAX or not a plain decimal (4294967297 used to run 1 tick),
# the baseline with a scenario's "faults" or --hal, --memory with --from-path or the baseline,
# and a memory command's option it does not read.
# Usage: cli_option_refusals.sh VMNAV_SIM SCENARIO_DIR WORK_DIR
set -euo pipefail
sim=$1; scenarios=$2; work=$3
rm -rf "$work" && mkdir -p "$work"
sc="$scenarios/exp1_object_5dof.json"
n=0
# refused WHY ARGS...: exit 2 and WHY (a grep pattern) in the message.
refused() {
  local why=$1; shift
  n=$((n + 1))
  local rc=0
  "$sim" "$@" > "$work/out$n.txt" 2>&1 || rc=$?
  if [ "$rc" -ne 2 ] || ! grep -q -- "$why" "$work/out$n.txt"; then
    cat "$work/out$n.txt"
    echo "cli_option_refusals: expected exit 2 and '$why' for: $*  (got exit $rc)"
    exit 1
  fi
}
run="--scenario $sc --out $work/run --quiet --no-plots"
for v in 4294967297 2147483648 0 -5 +5 " 5" 5x 1e3 ""; do
  refused "max-iterations needs a decimal integer" $run --from-path --max-iterations "$v"
done
# The largest value is accepted (the run converges long before).
rc=0; "$sim" $run --from-path --max-iterations 2147483647 > "$work/max.txt" 2>&1 || rc=$?
[ "$rc" -eq 0 ] || { cat "$work/max.txt"; echo "--max-iterations 2147483647: exit $rc"; exit 1; }

python3 - "$sc" "$work/exp1_faults.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
j["faults"] = {"feature_source": [{"type": "off", "start_s": 2, "duration_s": 1}]}
json.dump(j, open(sys.argv[2], "w"))
PY
refused 'has "faults"' --scenario "$work/exp1_faults.json" --out "$work/run" --quiet --no-plots \
        --controller baseline --max-iterations 5
refused "baseline controller has no hardware path" $run --controller baseline --hal --max-iterations 5
refused "never from a memory" $run --controller baseline --memory "$work/none.vmm" --max-iterations 5
refused "contradict" $run --from-path --memory "$work/none.vmm" --max-iterations 5
refused "memory build does not use --pose" memory build --scenario "$sc" --out "$work/m.vmm" --pose 0,0,0,0,0,0
refused "memory build does not use --memory" memory build --scenario "$sc" --out "$work/m.vmm" --memory x.vmm
refused "memory inspect does not use --scenario" memory inspect "$work/none.vmm" --scenario "$sc"
refused "memory plan does not use --out" memory plan --memory "$work/none.vmm" --scenario "$sc" --out x
[ ! -e "$work/m.vmm" ] || { echo "a refused memory build wrote its file"; exit 1; }
echo "cli_option_refusals: ok ($n refusals)"

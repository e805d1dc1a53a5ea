#!/usr/bin/env bash
# The run hashes of experiments 1 and 3 against the pinned ones (tests/replay/run_hashes.txt):
# records each scenario with vmnav-sim, replays it with vmnav-replay (which must MATCH its own
# recording), and compares the run hash with the pinned value, which README.md must list too.
# Usage: pinned_run_hashes.sh VMNAV_SIM VMNAV_REPLAY SOURCE_DIR WORK_DIR
set -euo pipefail
sim=$1; replay=$2; src=$3; work=$4
pins="$src/tests/replay/run_hashes.txt"
rm -rf "$work" && mkdir -p "$work"
status=0
checked=0
while read -r scenario pinned; do
  case "$scenario" in ''|'#'*) continue ;; esac
  "$sim" --scenario "$src/scenarios/$scenario.json" --out "$work/run-$scenario" --from-path --quiet \
         --no-plots --record "$work/$scenario.vmrp" > "$work/sim-$scenario.txt" 2>&1 \
    || { cat "$work/sim-$scenario.txt"; exit 1; }
  "$replay" "$work/$scenario.vmrp" > "$work/replay-$scenario.txt"
  grep -qx "vmnav-replay: MATCH" "$work/replay-$scenario.txt" || { cat "$work/replay-$scenario.txt"; exit 1; }
  got=$(grep -o 'run hash [0-9a-f]*' "$work/replay-$scenario.txt" | cut -d' ' -f3)
  if [ "$got" = "$pinned" ]; then
    echo "$scenario: run hash $got (pinned)"
    # README's table of the hashes is a copy of the pins: kept in step by this test.
    grep -q "$pinned" "$src/README.md" || { echo "$scenario: README.md does not list the pinned hash $pinned"; status=1; }
  else
    echo "$scenario: run hash $got, pinned $pinned: the navigator's outputs changed." \
         "If that is meant, update $pins and README.md, and re-run the Monte Carlo."
    status=1
  fi
  checked=$((checked + 1))
done < "$pins"
[ "$checked" -gt 0 ] || { echo "no pinned hash read from $pins"; exit 1; }
exit "$status"

#!/usr/bin/env bash
# One fuzz test (ctest fuzz_<name>, preset fuzz): copies the committed seed corpus into a
# scratch directory (libFuzzer adds its new inputs there, never to tests/fuzz/corpus/), runs
# the target with a fixed seed, a run cap and a time limit, and prints the figures: executions,
# exec/s, the initial and final cov/ft (libFuzzer's INITED and DONE lines, -print_final_stats).
# A crash or a broken invariant fails the test; the input is saved in <work>/crash-* and
# printed (hex) with the command that replays it.
# Usage: run_fuzzer.sh FUZZER CORPUS_DIR WORK_DIR SEED RUNS SECONDS [DICT]
set -euo pipefail
fuzzer=$1 corpus=$2 work=$3 seed=$4 runs=$5 seconds=$6 dict=${7:-}
name=$(basename "$corpus")
rm -rf "$work"
mkdir -p "$work/corpus"
cp "$corpus"/* "$work/corpus/"
seeds=$(ls "$work/corpus" | wc -l)
args=(-seed="$seed" -runs="$runs" -max_total_time="$seconds" -print_final_stats=1 -timeout=10
      -rss_limit_mb=2048 -error_exitcode=1 -artifact_prefix="$work/")
[ -n "$dict" ] && args+=(-dict="$dict")
echo "[fuzz] $name: $seeds seed inputs from $corpus (copied to $work/corpus)"
echo "[fuzz] $fuzzer ${args[*]} $work/corpus"
start=$(date +%s%N)
set +e
"$fuzzer" "${args[@]}" "$work/corpus" > "$work/fuzz.log" 2>&1
rc=$?
set -e
elapsed_ms=$(( ($(date +%s%N) - start) / 1000000 ))
grep -E "^#[0-9]+[[:space:]]+INITED" "$work/fuzz.log" | sed "s/^/[fuzz] $name initial: /" || true
grep -E "^#[0-9]+[[:space:]]+DONE" "$work/fuzz.log" | sed "s/^/[fuzz] $name final:   /" || true
grep -E "^stat::" "$work/fuzz.log" | sed "s/^/[fuzz] $name /" || true
echo "[fuzz] $name: corpus now $(ls "$work/corpus" | wc -l) inputs; wall time $((elapsed_ms / 1000)).$(printf %03d $((elapsed_ms % 1000))) s; exit $rc"
if [ "$rc" -ne 0 ]; then
  echo "[fuzz] $name FAILED; the end of libFuzzer's log ($work/fuzz.log):"
  tail -n 60 "$work/fuzz.log"
  for a in "$work"/crash-* "$work"/leak-* "$work"/timeout-* "$work"/oom-*; do
    [ -e "$a" ] || continue
    echo "[fuzz] reproducer $a ($(stat -c %s "$a") bytes); replay: $fuzzer $a"
    od -A d -t x1 "$a" | head -n 40
  done
  exit 1
fi

#!/usr/bin/env bash
# The benchmarks (issue 8, docs/benchmarks.md): install what is missing, build the `bench`
# preset (Release), run vmnav-bench (ours against ViSP 3.5 and OpenCV, same inputs, same run;
# allocations; agreement; the tick call by call; CAN bus load), callgrind instruction counts per
# step, the Cortex-M7 figures, the executive at 1 kHz next to cyclictest; write out/bench/.
# Usage: bash scripts/bench.sh [output-dir]     (default: out/bench)
# Env: VMNAV_BENCH_MIN_TIME (s per case, default 0.5), VMNAV_BENCH_TICKS (executive, default 10000),
# VMNAV_BENCH_REPLAY_REPS (repetitions of each recorded tick, default 21).
# Exit status: vmnav-bench's (1: one of our cases allocates, or an agreement check failed), or 1
# when a replayed tick's output differs from its recording.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/deps.sh
vmnav_install_debs libbenchmark-dev libopencv-dev libvisp-core-dev libvisp-vision-dev \
  libvisp-visual-features-dev libvisp-vs-dev valgrind rt-tests gnuplot-nox
out=${1:-out/bench}
min_time=${VMNAV_BENCH_MIN_TIME:-0.5}
ticks=${VMNAV_BENCH_TICKS:-10000}
replay_reps=${VMNAV_BENCH_REPLAY_REPS:-21}
mkdir -p "$out"
cmake --preset bench
cmake --build --preset bench
# The executive's inputs (exp1's path and first frame, written by a hal test) and vmnav-fw.
cmake --build build/bench -j2 --target vmnav-fw test_hal_navigation
md="$out/results.md"

echo "== machine"
{
  echo "cpu: $(lscpu | sed -n 's/^Model name: *//p')"
  echo "cores: $(nproc), kernel: $(uname -srv)"
  echo "load before the run: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "compiler: $(g++ --version | head -n 1); build: preset bench (Release, -O3)"
  echo "libraries: ViSP $(dpkg-query -W -f='${Version}' libvisp-core-dev), OpenCV $(dpkg-query -W -f='${Version}' libopencv-dev), Google Benchmark $(dpkg-query -W -f='${Version}' libbenchmark-dev)"
} | tee "$out/machine.txt"

echo "== vmnav-bench (min time $min_time s per case)"
rc=0
build/bench/bin/vmnav-bench --out "$out" --benchmark_min_time="$min_time" --benchmark_color=false 2>&1 |
  tee "$out/vmnav-bench.txt" || rc=$?  # pipefail: vmnav-bench's status

echo "== callgrind: instructions per navigator step (host, Release)"
steps=100
first_steps=20
{
  echo
  echo "## Instructions per step (callgrind, host x86-64, $steps steps after 10 warm-up; first tick: $first_steps loads)"
  echo
  echo "| n | ours, default (RANSAC on) | ours, RANSAC off | first tick after load (both sets fresh) |"
  echo "|---|---|---|---|"
} >> "$md"
echo "n,ir_per_step_default,ir_per_step_norobust,ir_first_tick" > "$out/callgrind.csv"
for n in 4 16 64; do
  row="$n"
  for mode in robust norobust first; do
    f="$out/callgrind.$n.$mode.out"
    k=$steps; [ "$mode" = first ] && k=$first_steps
    valgrind --tool=callgrind --instr-atstart=no --callgrind-out-file="$f" \
      build/bench/bin/vmnav-bench-steps "$n" "$k" "$mode" > /dev/null 2>&1
    ir=$(sed -n "s/^totals: *//p" "$f" | head -n 1)
    row="$row,$((ir / k))"
  done
  echo "$row" | tee -a "$out/callgrind.csv"
  IFS=, read -r a b c d <<< "$row"
  echo "| $a | $b | $c | $d |" >> "$md"
done

echo "== every tick of exp1 and exp3, input by input (vmnav-bench-replay, $replay_reps repetitions a tick)"
# The recorded runs (vmnav-sim --record, lockstep: the same run on every machine) replayed tick
# by tick, each tick's median over the repetitions: the worst tick of a real path (a set
# change with up to 64 points) without the machine's noise, and that noise beside it.
cmake --build build/bench -j2 --target vmnav-sim vmnav-bench-replay
{ echo; echo "## Every tick of a recorded run (vmnav-bench-replay RUN.vmrp $replay_reps, host, Release)"; echo; echo '```'; } >> "$md"
for e in exp1_object_5dof exp3_corridor_2dof; do
  build/bench/bin/vmnav-sim --scenario "scenarios/$e.json" --out "$out/replay-$e" --from-path --quiet --no-plots \
    --record "$out/$e.vmrp" > /dev/null
  build/bench/bin/vmnav-bench-replay "$out/$e.vmrp" "$replay_reps" --csv "$out/replay_ticks_$e.csv" |
    tee -a "$md" || rc=1  # 1: an output differs from the recording
  gnuplot -e "csv='$out/replay_ticks_$e.csv'; png='$out/replay_ticks_${e%%_*}.png'; name='${e%%_*}'" bench/plot_replay.gp
done
echo '```' >> "$md"

echo "== noisy runs: the Monte Carlo's seeds 7000-7002 of exp1 and exp3, recorded and replayed"
# The runs above are noise-free. The Monte Carlo's (0.5 px noise, 5 % wrong tracks, random
# starts: tests/sim/noisy_camera.hpp) cost more a tick: RANSAC draws its samples, and the 8-point
# fits of noisy views are often too close to a double root for the certified solve (the SVD).
# test_monte_carlo records one seed's run (VMNAV_MC_SEED, VMNAV_MC_RECORD).
cmake --build build/bench -j2 --target test_monte_carlo vmnav-bench-replay
{ echo; echo "## Every tick of noisy runs (the Monte Carlo's seeds 7000-7002; vmnav-bench-replay RUN.vmrp $replay_reps)"; echo; echo '```'; } >> "$md"
for mc in 'Paper/MonteCarlo.*/0:exp1' 'Corridor/MonteCarlo.*/0:exp3'; do
  for seed in 7000 7001 7002; do
    f="$out/noisy_${mc##*:}_seed$seed.vmrp"
    VMNAV_MC_SEED=$seed VMNAV_MC_RECORD="$f" build/bench/bin/test_monte_carlo --gtest_filter="${mc%%:*}" > /dev/null
    build/bench/bin/vmnav-bench-replay "$f" "$replay_reps" --csv "${f%.vmrp}.csv" | tee -a "$md" || rc=1
  done
done
echo '```' >> "$md"

echo "== Cortex-M7 image (instructions per tick of the replay, from ctest -R cross_m7)"
m7fig=build/host/tests/cross/m7/figures.txt
{ echo; echo "## Cortex-M7 image (qemu-system-arm -icount shift=0: 1 instruction = 1 ns)"; echo; } >> "$md"
if [ ! -f "$m7fig" ] && [ -f build/cortex-m7/bin/vmnav-replay-m7.elf ] && command -v qemu-system-arm > /dev/null; then
  cmake --build build/bench -j2 --target vmnav-sim vmnav-replay
  # A failed run's figures may be partial: not reported as measured.
  if bash tests/cross/cortex_m7_image.sh build/bench/bin/vmnav-sim build/bench/bin/vmnav-replay \
    build/cortex-m7/bin "$PWD" "$out/m7" > "$out/m7.log" 2>&1; then
    m7fig="$out/m7/figures.txt"
  else
    echo "the Cortex-M7 image run failed ($out/m7.log): no figures from it" | tee -a "$md"
  fi
fi
if [ -f "$m7fig" ]; then
  cp "$m7fig" "$out/m7_figures.txt"
  # Which run wrote them (a copy of ctest's may be older than this commit).
  echo "$m7fig, written $(date -u -r "$m7fig" '+%Y-%m-%d %H:%M UTC'); this commit: $(git rev-parse --short HEAD 2>/dev/null || echo '?')" | tee -a "$md"
  { echo '```'; cat "$m7fig"; echo '```'; } >> "$md"
  cat "$m7fig"
else
  echo "not measured in this run (no build/host/tests/cross/m7/figures.txt and no build/cortex-m7 image: run bash scripts/test.sh); the last measured figures are in README, Budgets" | tee -a "$md"
fi

echo "== the executive: vmnav-fw at 1 kHz, $ticks ticks, null port, next to cyclictest"
if build/bench/bin/test_hal_navigation --gtest_filter='BenchmarkInputs.*' > "$out/executive_inputs.log" 2>&1; then
  bash scripts/vcan_bench.sh build/bench "$ticks" null 2>&1 | tee "$out/executive.txt" ||
    echo "vmnav-fw or cyclictest failed (above)" | tee -a "$out/executive.txt"
else
  echo "not measured: the exp1 inputs could not be written (BenchmarkInputs test failed, $out/executive_inputs.log)" |
    tee "$out/executive.txt"
fi
{ echo; echo "## The executive at 1 kHz (scripts/vcan_bench.sh build/bench $ticks null)"; echo; echo '```'; cat "$out/executive.txt"; echo '```'; } >> "$md"

echo "== plot"
gnuplot -e "dat='$out/tick_cost.dat'; png='$out/tick_cost.png'" bench/plot.gp
{ echo; echo "## Machine"; echo; echo '```'; cat "$out/machine.txt"; echo '```'; echo; echo "Plot: tick_cost.png"; } >> "$md"
echo "[vmnav] benchmarks done (vmnav-bench exit code $rc); outputs in $out/:"
ls "$out"
exit $rc

#!/usr/bin/env bash
# The main job: the host simulation of the paper's first experiment, with its plots.
# Install what is missing, build the host preset, run vmnav-sim on scenarios/exp1_object_5dof.json.
# Fails (non-zero) when a plot is missing: trajectory, translation, thetau, velocity, memory .png.
# Usage: bash scripts/main.sh [output-dir]   (default: out/exp1)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/deps.sh
vmnav_install_debs
out=${1:-out/exp1}
cmake --preset host
cmake --build --preset host
mkdir -p "$out"
rc=0
build/host/bin/vmnav-sim --scenario scenarios/exp1_object_5dof.json --out "$out" || rc=$?
echo "[vmnav] main job done (vmnav-sim exit code $rc: 0 = converged); outputs in $out/:"
ls "$out"
# The job promises its plots: one missing or empty fails it (vmnav-sim deleted the old ones).
missing=0
for png in trajectory.png translation.png thetau.png velocity.png memory.png; do
  [ -s "$out/$png" ] || { echo "[vmnav] error: $out/$png missing or empty" >&2; missing=1; }
done
if [ "$missing" -ne 0 ] && [ "$rc" -eq 0 ]; then rc=3; fi  # 3: an output not written
exit $rc

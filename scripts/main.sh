#!/usr/bin/env bash
# The main job: the host simulation of the paper's first experiment, with its plots.
# Install what is missing, build the host preset, run vmnav-sim on scenarios/exp1_object_5dof.json.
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
exit $rc

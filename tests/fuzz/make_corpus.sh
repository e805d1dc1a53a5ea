#!/usr/bin/env bash
# Regenerates the committed seed corpus tests/fuzz/corpus/ from real inputs, with the programs
# of the fuzz build (cmake --preset fuzz && cmake --build --preset fuzz):
#   memory_file/  cut-downs of exp1's memory as `vmnav-sim memory build` learns it, written by
#                 the core's writer (vmnav-fuzz-corpus, make_corpus.cpp)
#   scenario/     the scenario files of scenarios/
#   wire/         frame streams produced by the wire encoder (vmnav-fuzz-corpus)
#   datagrams/    feature, prediction, view and view request datagrams as their encoders write them
#                 (vmnav-fuzz-corpus)
# Usage: bash tests/fuzz/make_corpus.sh [BUILD_DIR (default build/fuzz)]
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=${1:-build/fuzz}/bin
out=tests/fuzz/corpus
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
rm -rf "$out/memory_file" "$out/scenario" "$out/wire" "$out/datagrams"
mkdir -p "$out/memory_file" "$out/scenario" "$out/wire" "$out/datagrams"
"$bin/vmnav-sim" memory build --scenario scenarios/exp1_object_5dof.json --out "$tmp/exp1.vmm" > "$tmp/learn.log"
"$bin/vmnav-fuzz-corpus" "$tmp/exp1.vmm" "$out"
cp scenarios/*.json "$out/scenario/"
ls -l "$out"/*

#!/usr/bin/env bash
# The fixture of the cross tests (tests/cross/CMakeLists.txt): brings each configured preset
# build DIR... (build/aarch64, build/cortex-m7) up to date before its images are tested, so a
# host ctest after a change never tests stale images. A no-op after scripts/test.sh, which has
# just built them. A DIR that is not configured is left alone: its tests skip (exit 77) and say
# why. Fails only when a configured build fails.
set -euo pipefail
for dir in "$@"; do
  if [ ! -f "$dir/CMakeCache.txt" ]; then
    echo "cross images: $dir is not configured (its preset was not built): its tests will skip"
    continue
  fi
  start=$(date +%s)
  cmake --build "$dir" -j"$(nproc)" > "$dir/.fixture-build.log" 2>&1 || {
    echo "FAIL: cmake --build $dir:"; tail -30 "$dir/.fixture-build.log"; exit 1; }
  echo "cross images: $dir up to date ($(( $(date +%s) - start )) s)"
done

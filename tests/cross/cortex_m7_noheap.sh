#!/usr/bin/env bash
# Link-time proof of "no heap" on the Cortex-M7 image (issue 6). The images link with malloc,
# free, calloc, realloc, _sbrk, their newlib _r forms and operator new/delete wrapped and left
# undefined (hal/boards/mps2_an500/CMakeLists.txt). This checks that the check itself works:
# the same probe links without an allocation and must fail to link with one, on exactly the
# wrapped symbols. Exit 77 (skip) when the cortex-m7 build tree is missing.
# Usage: cortex_m7_noheap.sh M7_BUILD_DIR WORK_DIR
set -uo pipefail
b=$1; work=$2
if [ ! -f "$b/CMakeCache.txt" ]; then
  echo "SKIP: $b not configured (cmake --preset cortex-m7)"; exit 77
fi
mkdir -p "$work"
if ! cmake --build "$b" --target vmnav-heap-probe-control > "$work/control.log" 2>&1; then
  cat "$work/control.log"; echo "FAIL: the control probe (no allocation) does not link"; exit 1
fi
echo "control probe (no allocation): links"
if cmake --build "$b" --target vmnav-heap-probe-alloc > "$work/alloc.log" 2>&1; then
  echo "FAIL: the allocating probe linked: the heap check does not work"; exit 1
fi
grep -o "undefined reference to \`__wrap_[A-Za-z0-9_]*'" "$work/alloc.log" | sort -u | tee "$work/refs.txt"
for s in __wrap__Znaj __wrap_malloc __wrap_free __wrap__ZdaPv; do
  grep -q "$s'" "$work/refs.txt" || { cat "$work/alloc.log"; echo "FAIL: no undefined $s"; exit 1; }
done
echo "allocating probe: the link fails on the wrapped allocator entry points (as it must)"

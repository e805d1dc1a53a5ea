# Sourced by the aarch64 test scripts (tests/cross/aarch64.cmake).

# require_aarch64 BIN PROGRAM...: sets $qemu; exits 77 (skip, reason printed) when
# qemu-aarch64 or a program is missing, 1 when a program is not a static aarch64 executable.
require_aarch64() {
  local bin=$1 p; shift
  qemu="$(command -v qemu-aarch64 || true)"
  [ -n "$qemu" ] || { echo "SKIP: qemu-aarch64 not installed (apt-get install qemu-user)"; exit 77; }
  for p in "$@"; do
    [ -x "$bin/$p" ] || { echo "SKIP: no $bin/$p (cmake --preset aarch64 && cmake --build --preset aarch64)"; exit 77; }
  done
  for p in "$@"; do check_static_aarch64 "$bin/$p"; done
}

# check_static_aarch64 FILE: fails unless FILE is a 64-bit aarch64 ELF executable with no
# program interpreter and no dynamic section: it runs under qemu-aarch64 (and on a target)
# without an aarch64 sysroot.
check_static_aarch64() {
  local f=$1 h l
  command -v readelf > /dev/null || { echo "FAIL: readelf (binutils) not installed"; exit 1; }
  h=$(readelf -h "$f") || { echo "FAIL: $f is not an ELF file"; exit 1; }
  grep -q 'Class: *ELF64' <<< "$h" && grep -q 'Machine: *AArch64' <<< "$h" &&
    grep -q 'Type: *EXEC' <<< "$h" || { echo "FAIL: $f is not an aarch64 ELF64 executable:"; echo "$h"; exit 1; }
  l=$(readelf -lW "$f")
  if grep -q 'INTERP' <<< "$l" || grep -q 'DYNAMIC' <<< "$l"; then
    echo "FAIL: $f is dynamically linked:"; grep -E 'INTERP|DYNAMIC|interpreter' <<< "$l"; exit 1
  fi
  echo "$f: static aarch64 ELF64 executable, $(stat -c %s "$f") bytes"
}

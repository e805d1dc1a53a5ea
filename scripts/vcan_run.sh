#!/usr/bin/env bash
# Runs a command where a virtual CAN interface vcan0 exists (the vcan tests use it):
#   1. natively, when vcan0 exists or can be created here (root + the vcan module);
#   2. else inside Debian's user-mode Linux (package user-mode-linux: a Linux 6.1 kernel that
#      runs as a normal process with the host's / as its root, and ships the CAN modules);
#   3. else it prints "SKIP: <why>" and exits 77 (ctest reports the test as skipped).
# Usage: scripts/vcan_run.sh COMMAND [ARGS...]     exit status: the command's (or 77)
# Environment: VMNAV_VCAN_MODE=native|uml|auto (default auto), VMNAV_UML_MEM (default 384M).
set -uo pipefail
if [ $# -lt 1 ]; then
  echo "usage: $0 COMMAND [ARGS...]" >&2
  exit 2
fi
mode="${VMNAV_VCAN_MODE:-auto}"
export PATH="/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin:$PATH"

native_vcan() {
  ip link show vcan0 >/dev/null 2>&1 && return 0
  [ "$(id -u)" -eq 0 ] || return 1
  modprobe vcan >/dev/null 2>&1 || true
  ip link add dev vcan0 type vcan >/dev/null 2>&1 || return 1
  ip link set up vcan0 >/dev/null 2>&1 || return 1
  return 0
}

# Tells the tests that vcan0 is promised: its absence is then a failure, not a skip.
export VMNAV_REQUIRE_VCAN=1
if [ "$mode" != "uml" ] && native_vcan; then
  echo "[vcan_run] native vcan0"
  exec "$@"
fi
if [ "$mode" = "native" ]; then
  echo "SKIP: VMNAV_VCAN_MODE=native but vcan0 cannot be created here"
  exit 77
fi

uml_kernel="$(command -v linux || true)"
uml_modules="$(ls -d /usr/lib/uml/modules/*/ 2>/dev/null | head -n1)"
if [ -z "$uml_kernel" ] || [ -z "$uml_modules" ]; then
  echo "SKIP: no vcan here (kernel without CAN, or not root) and user-mode Linux is not installed (apt-get install user-mode-linux)"
  exit 77
fi
for m in kernel/net/can/can.ko kernel/net/can/can-raw.ko kernel/drivers/net/can/dev/can-dev.ko kernel/drivers/net/can/vcan.ko; do
  if [ ! -f "$uml_modules$m" ]; then
    echo "SKIP: user-mode Linux modules lack $m"
    exit 77
  fi
done

work="$(mktemp -d /tmp/vmnav-uml.XXXXXX)"
trap 'rm -rf "$work"' EXIT
# The command, its working directory and its environment, replayed inside the guest.
{
  echo '#!/bin/sh'
  echo 'export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin'
  echo 'mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev 2>/dev/null'
  echo 'mkdir -p /dev/shm; mount -t tmpfs shm /dev/shm 2>/dev/null'
  echo "M=$uml_modules"
  echo 'insmod $M/kernel/net/can/can.ko && insmod $M/kernel/net/can/can-raw.ko &&'
  echo '  insmod $M/kernel/drivers/net/can/dev/can-dev.ko && insmod $M/kernel/drivers/net/can/vcan.ko &&'
  echo '  ip link add dev vcan0 type vcan && ip link set up vcan0 && ip link set up lo'
  echo "if [ \$? -ne 0 ]; then echo 'uml: vcan setup failed' > $work/out.txt; echo 90 > $work/status; halt -f; fi"
  while IFS='=' read -r -d '' name value; do
    case "$name" in
      VMNAV_*|GTEST_*|HOME|LANG|LC_ALL|TMPDIR) printf 'export %s=%q\n' "$name" "$value" ;;
    esac
  done < <(env -0)  # this shell's environment now (/proc/self/environ is the one it started with)
  printf 'cd %q\n' "$PWD"
  printf '%q ' "$@"
  echo "> $work/out.txt 2>&1 < /dev/null"
  echo "echo \$? > $work/status"
  echo 'sync; halt -f'
} > "$work/init.sh"
chmod +x "$work/init.sh"
echo "[vcan_run] no native vcan: running inside user-mode Linux ($uml_modules)"
"$uml_kernel" mem="${VMNAV_UML_MEM:-384M}" rootfstype=hostfs rootflags=/ rw init="$work/init.sh" \
  con=null con0=null,fd:1 </dev/null >"$work/console.txt" 2>&1
cat "$work/out.txt" 2>/dev/null
if [ ! -s "$work/status" ]; then
  echo "[vcan_run] user-mode Linux ended without a status; console:" >&2
  tail -n 30 "$work/console.txt" >&2
  exit 91
fi
exit "$(cat "$work/status")"

#!/usr/bin/env bash
# Installs the Debian packages vmnav needs (only those missing), saying what it installs.
# Sourced by scripts/main.sh and scripts/test.sh. Needs root (or sudo) on a fresh machine.
set -euo pipefail
VMNAV_DEBS=(cmake make g++ libeigen3-dev libgtest-dev googletest nlohmann-json3-dev gnuplot-nox
  user-mode-linux kmod can-utils iproute2 python3-canmatrix  # vcan tests (hal), DBC check
  graphviz  # the memory graph picture (vmnav-sim memory ..., memory.png)
  rt-tests  # cyclictest: the reference of scripts/vcan_bench.sh
  clang  # the golden-replay test builds the core with clang too
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm  # cortex-m7 image
  g++-aarch64-linux-gnu qemu-user  # aarch64 image (static), run under qemu-aarch64
  clang-tidy cppcheck  # static analysis of core/ and hal/
  libclang-rt-14-dev  # clang's ASan/UBSan runtimes and libFuzzer (presets sanitize and fuzz)
  llvm)  # llvm-symbolizer: file:line in sanitizer and libFuzzer stack traces
vmnav_install_debs() {
  local missing=()
  for p in "${VMNAV_DEBS[@]}" "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  if ((${#missing[@]})); then
    echo "[vmnav] installing Debian packages: ${missing[*]}"
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
  else
    echo "[vmnav] Debian packages present: ${VMNAV_DEBS[*]} $*"
  fi
}

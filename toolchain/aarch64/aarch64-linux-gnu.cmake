# aarch64 Linux, Debian's cross compiler (apt-get install g++-aarch64-linux-gnu qemu-user).
# Preset aarch64: cmake --preset aarch64 && cmake --build --preset aarch64
#   -> build/aarch64/bin/vmnav-fw, vmnav-replay: static executables, run with qemu-aarch64.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

set(VMNAV_AARCH64_TRIPLE aarch64-linux-gnu)
set(CMAKE_C_COMPILER ${VMNAV_AARCH64_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${VMNAV_AARCH64_TRIPLE}-g++)

# No -march/-mcpu: the baseline armv8-a. Determinism (PLATFORM.md) needs no fused multiply-add
# anywhere: the core sets -ffp-contract=off on itself and its consumers; here it also covers
# every other translation unit (GCC contracts by default, and aarch64 has fmadd).
set(CMAKE_C_FLAGS_INIT "-ffp-contract=off")
set(CMAKE_CXX_FLAGS_INIT "-ffp-contract=off")

# Fully static: the programs run under qemu-aarch64 (and on a target) without an aarch64
# sysroot at run time.
set(CMAKE_EXE_LINKER_FLAGS_INIT "-static")

# Libraries and headers from the cross sysroot only; build tools from the host.
set(CMAKE_FIND_ROOT_PATH /usr/${VMNAV_AARCH64_TRIPLE})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# Eigen is header-only and architecture independent, but Debian installs it for the host only
# (/usr/share/eigen3/cmake, /usr/include/eigen3), outside the sysroot: point find_package at
# that one package explicitly (an explicit <Pkg>_DIR is not re-rooted) instead of opening
# the package search to the whole host.
if(NOT Eigen3_DIR AND EXISTS /usr/share/eigen3/cmake/Eigen3Config.cmake)
  set(Eigen3_DIR /usr/share/eigen3/cmake CACHE PATH "Eigen3Config.cmake (host, header-only)")
endif()

# try_run, add_test and ctest run aarch64 programs through user-mode QEMU when it is there.
find_program(VMNAV_QEMU_AARCH64 qemu-aarch64 NO_CMAKE_FIND_ROOT_PATH)
if(VMNAV_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${VMNAV_QEMU_AARCH64})
endif()

cmake_minimum_required(VERSION 3.20)
project(vmnav VERSION 0.1.0 LANGUAGES CXX)

# Options -------------------------------------------------------------------
option(VMNAV_BUILD_TESTS "Build the test suite (host only)" ON)
option(VMNAV_BUILD_SIM "Build the host simulation (sim_hal, vmnav-sim)" ON)
option(VMNAV_REAL_FLOAT "Use float instead of double for vmnav::Real (not supported yet: refused)" OFF)
option(VMNAV_FUZZ "Build the libFuzzer targets of tests/fuzz/ (clang; preset fuzz)" OFF)

# Real = float does not build, and nothing tests it: the output hashes and the replay format
# read 64-bit coordinates (static_assert in navigator.cpp), and the parameter defaults are
# double literals that change value as floats (-Werror=float-conversion). A clear refusal
# here rather than a wall of compile errors; the switch stays in core/include/vmnav/core/config.hpp.
if(VMNAV_REAL_FLOAT)
  message(FATAL_ERROR "VMNAV_REAL_FLOAT=ON (Real = float) is not supported: the core's hashes, the replay "
                      "format and the parameter defaults assume double. Configure with VMNAV_REAL_FLOAT=OFF.")
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# All programs land in <build>/bin (the README points at build/host/bin).
if(NOT CMAKE_RUNTIME_OUTPUT_DIRECTORY)
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_subdirectory(core)
set(VMNAV_BOARD "" CACHE STRING "Bare-metal board port to build (hal/boards/<name>): mps2_an500 or empty")
if(NOT VMNAV_BOARD)
  add_subdirectory(toolchain/replay)  # vmnav-replay (stdio): host and Linux targets
endif()

if(CMAKE_CROSSCOMPILING)
  # Cross builds (toolchain/, presets cortex-m7 and aarch64): the core, the portable hal,
  # and per target the Linux hal + vmnav-fw (aarch64) or the board port + image (Cortex-M7).
  add_subdirectory(hal)
  if(VMNAV_BOARD STREQUAL "mps2_an500")
    add_subdirectory(toolchain/cortex-m7)
  endif()
  return()
endif()

add_subdirectory(hal)
if(VMNAV_BUILD_SIM)
  add_subdirectory(sim_hal)
endif()

if(VMNAV_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# Benchmarks (issue 8, docs/benchmarks.md): host only (cross builds returned above), preset bench.
option(VMNAV_BUILD_BENCH "Build vmnav-bench (bench/: Google Benchmark against ViSP 3.5 and OpenCV)" OFF)
if(VMNAV_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(VMNAV_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()

# Install + export: an outside project does find_package(vmnav) and links vmnav::core.
include(CMakePackageConfigHelpers)
include(GNUInstallDirs)
install(EXPORT vmnavTargets NAMESPACE vmnav:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vmnav)
configure_package_config_file(cmake/vmnavConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/vmnavConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vmnav)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/vmnavConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/vmnavConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/vmnavConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vmnav)

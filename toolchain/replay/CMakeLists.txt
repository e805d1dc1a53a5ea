# vmnav-replay: the golden-replay program (vmnav_replay.cpp). Built as part of the project,
# or standalone (cmake -S toolchain/replay) with any compiler / flags: the determinism test
# (tests/replay/) builds it with gcc and clang at -O0 and -O2 and compares the hashes.
cmake_minimum_required(VERSION 3.20)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(vmnav_replay LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../../core ${CMAKE_CURRENT_BINARY_DIR}/core)
endif()
add_executable(vmnav-replay ${CMAKE_CURRENT_LIST_DIR}/vmnav_replay.cpp)
target_link_libraries(vmnav-replay PRIVATE vmnav::core)
target_compile_options(vmnav-replay PRIVATE -Wall -Wextra -fno-exceptions -fno-rtti -ffp-contract=off)

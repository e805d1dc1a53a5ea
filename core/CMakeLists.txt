# vmnav::core -- the pure control core. No heap, no exceptions, no RTTI, no OS/I-O.
# Every .cpp under core/src is part of it; headers live under core/include/vmnav/core.
include(GNUInstallDirs)  # before the INSTALL_INTERFACE below uses CMAKE_INSTALL_INCLUDEDIR
file(GLOB VMNAV_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(vmnav_core STATIC ${VMNAV_CORE_SOURCES})
add_library(vmnav::core ALIAS vmnav_core)
set_target_properties(vmnav_core PROPERTIES EXPORT_NAME core OUTPUT_NAME vmnav_core)

target_include_directories(vmnav_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(vmnav_core PUBLIC Eigen3::Eigen)
target_compile_features(vmnav_core PUBLIC cxx_std_17)

# PUBLIC: every translation unit that sees the core's Eigen types must agree on them
# (layout/alignment), and SIMD kernels fuse multiply-adds (PLATFORM.md: determinism).
target_compile_definitions(vmnav_core PUBLIC EIGEN_DONT_VECTORIZE EIGEN_MPL2_ONLY
  $<$<BOOL:${VMNAV_REAL_FLOAT}>:VMNAV_REAL_FLOAT=1>)

# PRIVATE: the rules of core/. -ffp-contract=off: no fused multiply-add, so every target
# rounds the same way; -fno-math-errno: sqrt becomes the (correctly rounded) instruction.
target_compile_options(vmnav_core PRIVATE
  -Wall -Wextra -Wpedantic -Werror -Wshadow -Wconversion -Wno-sign-conversion
  -fno-exceptions -fno-rtti -ffp-contract=off -fno-math-errno)
# Consumers inline core headers: they must not contract either.
target_compile_options(vmnav_core INTERFACE -ffp-contract=off)

install(TARGETS vmnav_core EXPORT vmnavTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

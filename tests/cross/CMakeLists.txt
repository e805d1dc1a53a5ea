# Tests of the cross-compiled images (issue 6). They run host-side (ctest of the host preset)
# and use the images the README's test command builds first (presets cortex-m7 and aarch64,
# in build/cortex-m7 and build/aarch64). A missing image is a skip (exit 77) that says so.
# Label cross: the sanitize preset excludes it (the images are uninstrumented builds of their
# own presets, run under QEMU: nothing of the instrumented build is tested).
set(VMNAV_CROSS_M7_BIN ${PROJECT_SOURCE_DIR}/build/cortex-m7/bin CACHE PATH "Cortex-M7 images (preset cortex-m7)")
set(VMNAV_CROSS_AARCH64_BIN ${PROJECT_SOURCE_DIR}/build/aarch64/bin CACHE PATH "aarch64 programs (preset aarch64)")
include(${CMAKE_CURRENT_SOURCE_DIR}/aarch64.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/cortex_m7.cmake OPTIONAL)

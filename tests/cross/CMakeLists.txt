# Tests of the cross-compiled images (issue 6). They run host-side (ctest of the host preset)
# and use the images the README's test command builds first (presets cortex-m7 and aarch64,
# in build/cortex-m7 and build/aarch64). A missing image is a skip (exit 77) that says so.
# Label cross: the sanitize preset excludes it (the images are uninstrumented builds of their
# own presets, run under QEMU: nothing of the instrumented build is tested).
set(VMNAV_CROSS_M7_BIN ${PROJECT_SOURCE_DIR}/build/cortex-m7/bin CACHE PATH "Cortex-M7 images (preset cortex-m7)")
set(VMNAV_CROSS_AARCH64_BIN ${PROJECT_SOURCE_DIR}/build/aarch64/bin CACHE PATH "aarch64 programs (preset aarch64)")
# Every cross test needs its images up to date: a host ctest after a change would otherwise
# test the images of an older commit (an aarch64 vmnav-fw without an option its test passes
# failed that way once). The fixture rebuilds each configured preset first (build_images.sh).
get_filename_component(VMNAV_CROSS_M7_BUILD ${VMNAV_CROSS_M7_BIN} DIRECTORY)
get_filename_component(VMNAV_CROSS_AARCH64_BUILD ${VMNAV_CROSS_AARCH64_BIN} DIRECTORY)
add_test(NAME cross_images_up_to_date
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/build_images.sh ${VMNAV_CROSS_AARCH64_BUILD} ${VMNAV_CROSS_M7_BUILD})
set_tests_properties(cross_images_up_to_date PROPERTIES LABELS cross FIXTURES_SETUP cross_images TIMEOUT 1800)
include(${CMAKE_CURRENT_SOURCE_DIR}/aarch64.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/cortex_m7.cmake OPTIONAL)
foreach(t cross_m7_replay_and_budgets cross_m7_noheap_link cross_aarch64_replay cross_aarch64_fw_cli
          hal_vcan_loopback_aarch64)
  if(TEST ${t})
    set_tests_properties(${t} PROPERTIES FIXTURES_REQUIRED cross_images)
  endif()
endforeach()

# The Cortex-M7 images (preset cortex-m7, board mps2_an500), run by the tests under
#   qemu-system-arm -M mps2-an500 -nographic -semihosting-config enable=on,target=native,arg=...
#
#   vmnav-replay-m7.elf   the golden replay (replay::run) over semihosting, with the tick
#                         source timing every navigator step and the stack high-water mark.
#   heap probes           two tiny images built only on request (EXCLUDE_FROM_ALL): the
#                         control links, the allocating one must not (tests/cross/).
function(vmnav_m7_image name)
  add_executable(${name} ${ARGN})
  set_target_properties(${name} PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${VMNAV_BOARD_LINKER_SCRIPT})
  target_link_libraries(${name} PRIVATE vmnav::board)
  target_link_options(${name} PRIVATE ${VMNAV_BOARD_LINK_OPTIONS} -Wl,-Map=$<TARGET_FILE:${name}>.map
                      -Wl,--print-memory-usage)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Werror)
endfunction()

vmnav_m7_image(vmnav-replay-m7 replay_image.cpp)
target_link_libraries(vmnav-replay-m7 PRIVATE vmnav::core)

vmnav_m7_image(vmnav-heap-probe-control heap_probe.cpp)
vmnav_m7_image(vmnav-heap-probe-alloc heap_probe.cpp)
target_compile_definitions(vmnav-heap-probe-alloc PRIVATE VMNAV_PROBE_ALLOCATES=1)
set_target_properties(vmnav-heap-probe-control vmnav-heap-probe-alloc PROPERTIES EXCLUDE_FROM_ALL TRUE)

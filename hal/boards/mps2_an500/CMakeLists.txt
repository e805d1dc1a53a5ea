# Board port: QEMU mps2-an500 (Cortex-M7, fpv5-d16). Preset cortex-m7.
#   vmnav::board   startup + vector table, SysTick tick source, semihosting console
#   VMNAV_BOARD_LINK_OPTIONS   the image link: this linker script (regions = budgets) and the
#                  allocator entry points wrapped and left undefined, so that any heap use
#                  anywhere in the image (core, Eigen, libstdc++, newlib) fails the link.
add_library(vmnav_board STATIC startup.cpp semihosting.cpp systick_clock.cpp)
add_library(vmnav::board ALIAS vmnav_board)
target_include_directories(vmnav_board PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vmnav_board PUBLIC vmnav::hal)
target_compile_options(vmnav_board PRIVATE ${VMNAV_PORTABLE_OPTIONS})

# malloc & co, newlib's reentrant forms, _sbrk, and operator new/delete (32-bit mangling).
set(VMNAV_HEAP_SYMBOLS malloc free calloc realloc memalign aligned_alloc posix_memalign
    _malloc_r _free_r _calloc_r _realloc_r _memalign_r _sbrk _sbrk_r
    _Znwj _Znaj _ZnwjRKSt9nothrow_t _ZnajRKSt9nothrow_t _ZnwjSt11align_val_t _ZnajSt11align_val_t
    _ZdlPv _ZdaPv _ZdlPvj _ZdaPvj _ZdlPvSt11align_val_t _ZdaPvSt11align_val_t)
set(wraps "")
foreach(s ${VMNAV_HEAP_SYMBOLS})
  list(APPEND wraps "-Wl,--wrap=${s}")
endforeach()
set(VMNAV_BOARD_LINKER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld CACHE INTERNAL "")
set(VMNAV_BOARD_LINK_OPTIONS -T${VMNAV_BOARD_LINKER_SCRIPT} ${wraps} CACHE INTERNAL "")

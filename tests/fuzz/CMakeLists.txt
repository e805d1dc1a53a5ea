# libFuzzer targets (issue 7): preset fuzz (option VMNAV_FUZZ), clang only. The libraries are
# built with -fsanitize=fuzzer-no-link,address,undefined (the preset's CMAKE_CXX_FLAGS); each
# target links libFuzzer's main (-fsanitize=fuzzer). docs/sanitizers-and-fuzzing.md.
#
# One ctest entry per target (fuzz_<name>): run_fuzzer.sh copies corpus/<name>/ into a scratch
# directory (the committed corpus is never written), runs the target with a fixed -seed, a
# -runs cap and -max_total_time, and prints the executions and the final cov/ft.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "VMNAV_FUZZ needs clang (libFuzzer): use the fuzz preset")
endif()

set(VMNAV_FUZZ_SEED 1 CACHE STRING "libFuzzer -seed of the fuzz tests")
set(VMNAV_FUZZ_SECONDS 20 CACHE STRING "libFuzzer -max_total_time of each fuzz test [s]")

# vmnav_add_fuzzer(NAME RUNS SOURCE LIBS...): target vmnav-fuzz-<NAME>, test fuzz_<NAME>.
# RUNS caps the executions (about 3/4 of what this machine does in VMNAV_FUZZ_SECONDS, so the
# run is the same every time here; a slower machine stops at the time limit instead).
function(vmnav_add_fuzzer name runs src)
  set(exe vmnav-fuzz-${name})
  add_executable(${exe} ${src})
  target_link_libraries(${exe} PRIVATE ${ARGN})
  target_compile_options(${exe} PRIVATE -Wall -Wextra)
  target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  set(dict ${CMAKE_CURRENT_SOURCE_DIR}/${name}.dict)
  if(NOT EXISTS ${dict})
    set(dict "")
  endif()
  add_test(NAME fuzz_${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:${exe}>
                   ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_CURRENT_BINARY_DIR}/work/${name}
                   ${VMNAV_FUZZ_SEED} ${runs} ${VMNAV_FUZZ_SECONDS} "${dict}")
  set_tests_properties(fuzz_${name} PROPERTIES LABELS fuzz TIMEOUT 300)
endfunction()

vmnav_add_fuzzer(memory_file 450000 fuzz_memory_file.cpp vmnav::core)
vmnav_add_fuzzer(wire 150000 fuzz_wire.cpp vmnav::wire)
if(TARGET vmnav::hal_linux)
  vmnav_add_fuzzer(datagrams 3000000 fuzz_datagrams.cpp vmnav::hal_linux)
endif()
if(TARGET vmnav::sim)
  vmnav_add_fuzzer(scenario 37500 fuzz_scenario.cpp vmnav::sim)
endif()

# Regenerates the committed seed corpus from real inputs (tests/fuzz/make_corpus.sh).
add_executable(vmnav-fuzz-corpus make_corpus.cpp)
target_link_libraries(vmnav-fuzz-corpus PRIVATE vmnav::wire vmnav::hal_linux)
target_compile_options(vmnav-fuzz-corpus PRIVATE -Wall -Wextra)

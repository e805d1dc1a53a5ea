include(GoogleTest)

# Test support: synthetic scenes, random poses (seeded), allocation counter.
add_library(vmnav_test_support STATIC support/synthetic.cpp)
target_include_directories(vmnav_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(vmnav_test_support PUBLIC vmnav::core GTest::gtest)

add_library(vmnav_alloc_counter OBJECT support/alloc_counter.cpp)
target_include_directories(vmnav_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)

# vmnav_add_test(NAME src...): one gtest binary, its tests discovered by ctest.
function(vmnav_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE vmnav_test_support GTest::gtest_main)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endfunction()

file(GLOB VMNAV_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.cpp)
foreach(src ${VMNAV_UNIT_TESTS})
  get_filename_component(n ${src} NAME_WE)
  vmnav_add_test(${n} ${src})
endforeach()

# No heap at run time: every core entry point called under an allocation counter.
file(GLOB VMNAV_NOHEAP_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/noheap/*.cpp)
if(VMNAV_NOHEAP_TESTS)
  add_executable(test_no_heap ${VMNAV_NOHEAP_TESTS} $<TARGET_OBJECTS:vmnav_alloc_counter>)
  target_include_directories(test_no_heap PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_link_libraries(test_no_heap PRIVATE vmnav_test_support GTest::gtest_main)
  gtest_discover_tests(test_no_heap DISCOVERY_TIMEOUT 60 PROPERTIES LABELS noheap)
endif()

add_subdirectory(consumer_check)

# --- Simulation tests (owned by sim_hal): tests/sim/test_*.cpp, linked with vmnav::sim. ---
if(TARGET vmnav::sim)
  file(GLOB VMNAV_SIM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/test_*.cpp)
  foreach(src ${VMNAV_SIM_TESTS})
    get_filename_component(n ${src} NAME_WE)
    vmnav_add_test(${n} ${src})
    target_link_libraries(${n} PRIVATE vmnav::sim)
    target_compile_definitions(${n} PRIVATE VMNAV_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios"
                                              VMNAV_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/sim/data")
  endforeach()
  # Golden replay: gcc and clang at -O0 and -O2 reproduce the recorded outputs bit for bit.
  # The sanitize preset excludes it by name: it rebuilds the core with plain gcc and clang.
  add_test(NAME replay_gcc_clang_O0_O2
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/replay/cross_compiler_replay.sh $<TARGET_FILE:vmnav-sim>
                   $<TARGET_FILE:vmnav-replay> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/replay)
  # It compiles with -j2 for ~3 min: PROCESSORS 2 keeps ctest -j2 from running another test
  # (a timing-sensitive one, say) beside it.
  set_tests_properties(replay_gcc_clang_O0_O2 PROPERTIES LABELS replay TIMEOUT 1800 PROCESSORS 2)
  # This build's run hashes against the pinned ones: a speed-up meant to be bit-identical is.
  add_test(NAME replay_run_hashes_pinned
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/replay/pinned_run_hashes.sh $<TARGET_FILE:vmnav-sim>
                   $<TARGET_FILE:vmnav-replay> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/pinned_hashes)
  set_tests_properties(replay_run_hashes_pinned PROPERTIES LABELS replay TIMEOUT 600)
  # The full-run no-heap replay counts allocations: link the counting allocator into it.
  add_test(NAME cli_memory_commands
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sim/cli_memory.sh $<TARGET_FILE:vmnav-sim>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli_memory)
  set_tests_properties(cli_memory_commands PROPERTIES LABELS sim)
  add_test(NAME cli_record_refusals
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sim/cli_record_refusals.sh $<TARGET_FILE:vmnav-sim>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli_record)
  set_tests_properties(cli_record_refusals PROPERTIES LABELS sim)
  add_test(NAME cli_plot_outputs
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sim/cli_plot_outputs.sh $<TARGET_FILE:vmnav-sim>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli_plot_outputs)
  set_tests_properties(cli_plot_outputs PROPERTIES LABELS sim)
  add_test(NAME cli_option_refusals
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sim/cli_option_refusals.sh $<TARGET_FILE:vmnav-sim>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli_option_refusals)
  set_tests_properties(cli_option_refusals PROPERTIES LABELS sim)
  if(TARGET test_sim_noheap_run)
    target_sources(test_sim_noheap_run PRIVATE $<TARGET_OBJECTS:vmnav_alloc_counter>)
  endif()
endif()
add_subdirectory(hal)
add_subdirectory(cross)
add_subdirectory(static)

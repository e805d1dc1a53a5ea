# hal/ tests (owned by hal). Host tests run everywhere; the vcan tests need a CAN-capable
# kernel and run through scripts/vcan_run.sh (native vcan, else user-mode Linux, else SKIP).
add_library(vmnav_hal_test_support STATIC dbc_reader.cpp)
target_include_directories(vmnav_hal_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(vmnav_hal_test_support PRIVATE -Wall -Wextra)

set(VMNAV_HAL_TEST_DEFS
  VMNAV_DBC_FILE="${PROJECT_SOURCE_DIR}/hal/can/vmnav.dbc"
  VMNAV_HAL_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  VMNAV_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios")

foreach(n test_hal_wire test_hal_receiver test_hal_executive test_hal_dbc)
  vmnav_add_test(${n} ${n}.cpp)
  target_link_libraries(${n} PRIVATE vmnav::hal vmnav_hal_test_support)
  target_compile_definitions(${n} PRIVATE ${VMNAV_HAL_TEST_DEFS})
endforeach()

# No heap in the portable code, and no OS / I-O include in it.
add_executable(test_hal_noheap test_hal_noheap.cpp $<TARGET_OBJECTS:vmnav_alloc_counter>)
target_include_directories(test_hal_noheap PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(test_hal_noheap PRIVATE vmnav::hal vmnav_hal_test_support vmnav_test_support GTest::gtest_main)
gtest_discover_tests(test_hal_noheap DISCOVERY_TIMEOUT 60 PROPERTIES LABELS noheap)
add_test(NAME hal_portable_includes
         COMMAND ${CMAKE_COMMAND} -DHAL_DIR=${PROJECT_SOURCE_DIR}/hal -P ${CMAKE_CURRENT_SOURCE_DIR}/check_portable_includes.cmake)
set_tests_properties(hal_portable_includes PROPERTIES LABELS unit)

if(TARGET vmnav::hal_linux)
  vmnav_add_test(test_hal_linux test_hal_linux.cpp)
  target_link_libraries(test_hal_linux PRIVATE vmnav::hal_linux vmnav_hal_test_support)
  target_compile_definitions(test_hal_linux PRIVATE ${VMNAV_HAL_TEST_DEFS})
endif()

if(TARGET vmnav-fw)
  vmnav_add_test(test_hal_fw test_hal_fw.cpp)
  target_compile_definitions(test_hal_fw PRIVATE VMNAV_FW_BIN="$<TARGET_FILE:vmnav-fw>")
  add_dependencies(test_hal_fw vmnav-fw)
endif()

# Tests that drive the navigator on the simulation's scenes (vmnav::sim builds the path).
if(TARGET vmnav::sim AND TARGET vmnav::hal_linux)
  vmnav_add_test(test_hal_navigation test_hal_navigation.cpp)
  target_link_libraries(test_hal_navigation PRIVATE vmnav::hal_linux vmnav::sim vmnav_hal_test_support)
  target_compile_definitions(test_hal_navigation PRIVATE ${VMNAV_HAL_TEST_DEFS}
                             VMNAV_HAL_TEST_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")
  if(TARGET vmnav-fw)  # the tests of vmnav-fw that need a path file (the sim builds it)
    target_compile_definitions(test_hal_navigation PRIVATE VMNAV_FW_BIN="$<TARGET_FILE:vmnav-fw>")
    add_dependencies(test_hal_navigation vmnav-fw)
  endif()
endif()

# vcan loopback tests: one ctest entry runs the whole binary where vcan0 exists (native, or
# user-mode Linux through scripts/vcan_run.sh); exit 77 = skipped with the reason printed.
# Label vcan: the sanitize preset excludes it (user-mode Linux cannot map ASan's shadow memory).
if(TARGET vmnav::sim AND TARGET vmnav::hal_linux AND TARGET vmnav-fw)
  add_executable(test_hal_vcan test_hal_vcan.cpp)
  target_link_libraries(test_hal_vcan PRIVATE vmnav::hal_linux vmnav::sim vmnav_hal_test_support
                        vmnav_test_support GTest::gtest_main)
  target_compile_options(test_hal_vcan PRIVATE -Wall -Wextra)
  target_compile_definitions(test_hal_vcan PRIVATE ${VMNAV_HAL_TEST_DEFS}
                             VMNAV_FW_BIN="$<TARGET_FILE:vmnav-fw>")
  add_dependencies(test_hal_vcan vmnav-fw)
  add_test(NAME hal_vcan_loopback
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/vcan_run.sh $<TARGET_FILE:test_hal_vcan>
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(hal_vcan_loopback PROPERTIES LABELS vcan SKIP_RETURN_CODE 77 TIMEOUT 600
                       RUN_SERIAL TRUE)
endif()

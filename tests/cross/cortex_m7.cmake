# Cortex-M7 image tests (issue 6); the image comes from the cortex-m7 preset.
if(TARGET vmnav-sim AND TARGET vmnav-replay)
  add_test(NAME cross_m7_replay_and_budgets
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cortex_m7_image.sh $<TARGET_FILE:vmnav-sim>
                   $<TARGET_FILE:vmnav-replay> ${VMNAV_CROSS_M7_BIN} ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/m7)
  set_tests_properties(cross_m7_replay_and_budgets PROPERTIES LABELS cross SKIP_RETURN_CODE 77 TIMEOUT 1800)
endif()
add_test(NAME cross_m7_noheap_link
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cortex_m7_noheap.sh ${VMNAV_CROSS_M7_BIN}/..
                 ${CMAKE_CURRENT_BINARY_DIR}/m7-noheap)
set_tests_properties(cross_m7_noheap_link PROPERTIES LABELS cross SKIP_RETURN_CODE 77 TIMEOUT 600)

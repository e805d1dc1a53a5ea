# Static analysis of core/ and hal/ (issue 7, item 5): clang-tidy (.clang-tidy) and cppcheck,
# scripts/static_analysis.sh; any finding fails. It uses this tree's compile_commands.json and
# configures (no build) a cortex-m7 tree under static_analysis/ for hal/boards.
# PROCESSORS = its jobs: ctest -j does not run timing-sensitive tests on an oversubscribed machine.
add_test(NAME static_analysis
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/static_analysis.sh ${CMAKE_BINARY_DIR})
set_tests_properties(static_analysis PROPERTIES LABELS static TIMEOUT 1200 PROCESSORS 2
                     ENVIRONMENT VMNAV_SA_JOBS=2)

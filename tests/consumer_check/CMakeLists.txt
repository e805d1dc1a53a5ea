# An outside project: install vmnav into a scratch prefix, then configure and build a tiny
# project that does find_package(vmnav) and links vmnav::core, and run it.
# Label consumer: the sanitize preset excludes it (the outside project is built without the
# sanitizer runtime and cannot link the instrumented library).
add_test(NAME consumer_find_package
  COMMAND ${CMAKE_COMMAND}
    -DVMNAV_BUILD_DIR=${CMAKE_BINARY_DIR}
    -DCONSUMER_SRC=${CMAKE_CURRENT_SOURCE_DIR}/project
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
    -DCXX=${CMAKE_CXX_COMPILER}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(consumer_find_package PROPERTIES LABELS consumer TIMEOUT 300)

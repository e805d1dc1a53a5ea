# hal/: the interfaces the core is driven through, and their Linux implementations.
add_library(vmnav_hal INTERFACE)
add_library(vmnav::hal ALIAS vmnav_hal)
target_include_directories(vmnav_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vmnav_hal INTERFACE vmnav::core)

# sim_hal/: the host simulation standing in for the hardware (host only; may allocate).
#   vmnav_sim (vmnav::sim): scene, pinhole camera/tracker, robot models, scenario files,
#   sequential IBVS baseline, lockstep runner and outputs.  vmnav-sim: the command line.
#   vmnav-rerecord: a golden recording brought up to date with this build (replay_writer.hpp).
find_package(nlohmann_json 3 REQUIRED)

file(GLOB VMNAV_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(vmnav_sim STATIC ${VMNAV_SIM_SOURCES})
add_library(vmnav::sim ALIAS vmnav_sim)
target_include_directories(vmnav_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vmnav_sim PUBLIC vmnav::core vmnav::hal nlohmann_json::nlohmann_json)
target_compile_options(vmnav_sim PRIVATE -Wall -Wextra)

add_executable(vmnav-sim app/vmnav_sim_main.cpp)
target_link_libraries(vmnav-sim PRIVATE vmnav::sim)
target_compile_options(vmnav-sim PRIVATE -Wall -Wextra)

add_executable(vmnav-rerecord app/vmnav_rerecord_main.cpp)
target_link_libraries(vmnav-rerecord PRIVATE vmnav::sim)
target_compile_options(vmnav-rerecord PRIVATE -Wall -Wextra)

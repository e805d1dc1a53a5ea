# vmnav-bench (issue 8, docs/benchmarks.md): Google Benchmark of the core against ViSP 3.5 and
# OpenCV on the same inputs. Host only, option VMNAV_BUILD_BENCH (preset `bench`); run by
# scripts/bench.sh. Debian packages: libbenchmark-dev, libvisp-{core,vision,visual-features,vs}-dev
# (they pull libopencv-dev), valgrind (callgrind.h).
find_package(benchmark REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core calib3d)
# Debian's ViSP 3.5 -dev packages ship no CMake config: headers and libraries by hand.
find_path(VISP_INCLUDE_DIR visp3/vision/vpHomography.h PATHS /usr/include/${CMAKE_LIBRARY_ARCHITECTURE})
if(NOT VISP_INCLUDE_DIR)
  message(FATAL_ERROR "ViSP headers not found (apt-get install libvisp-vs-dev libvisp-vision-dev ...)")
endif()
set(VISP_LIBRARIES "")
foreach(m vs visual_features vision core)
  find_library(VISP_${m}_LIBRARY visp_${m} REQUIRED)
  list(APPEND VISP_LIBRARIES ${VISP_${m}_LIBRARY})
endforeach()
find_path(VALGRIND_INCLUDE_DIR valgrind/callgrind.h REQUIRED)

add_executable(vmnav-bench main.cpp scene.cpp ours.cpp visp.cpp ocv.cpp alloc_counter.cpp)
target_include_directories(vmnav-bench SYSTEM PRIVATE ${VISP_INCLUDE_DIR} ${OpenCV_INCLUDE_DIRS} ${VALGRIND_INCLUDE_DIR})
target_link_libraries(vmnav-bench PRIVATE vmnav::core benchmark::benchmark ${VISP_LIBRARIES} ${OpenCV_LIBS})
target_compile_options(vmnav-bench PRIVATE -Wall -Wextra)

# The callgrind driver: the core only (see steps_driver.cpp for why).
add_executable(vmnav-bench-steps steps_driver.cpp scene.cpp ours.cpp)
target_include_directories(vmnav-bench-steps SYSTEM PRIVATE ${VALGRIND_INCLUDE_DIR})
target_link_libraries(vmnav-bench-steps PRIVATE vmnav::core)
target_compile_options(vmnav-bench-steps PRIVATE -Wall -Wextra)

# Every tick of a recorded run (vmnav-sim --record) timed input by input (replay_ticks.cpp).
add_executable(vmnav-bench-replay replay_ticks.cpp)
target_link_libraries(vmnav-bench-replay PRIVATE vmnav::core)
target_compile_options(vmnav-bench-replay PRIVATE -Wall -Wextra)

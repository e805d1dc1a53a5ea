# hal/: the interfaces the core is driven through, and their Linux implementations.
#
#   vmnav::wire       hal/wire/   CAN wire format (encoder/decoder, CRC-8/AUTOSAR, reference
#                                 receiver). Portable: core rules, depends on vmnav::core only.
#   vmnav::hal        hal/        interfaces (include/vmnav/hal/) and portable glue (executive,
#                                 tick statistics, CAN velocity sink, navigation task).
#                                 Core rules too: a board port reuses it as is.
#   vmnav::hal_linux  hal/linux/  Linux implementations: monotonic clock, real-time setup,
#                                 SocketCAN port, UNIX-socket feature source, watchdog,
#                                 image-path file. POSIX + SocketCAN; host only.
#   vmnav-fw          hal/app/    the firmware program (Linux).

# The compile rules of core/ (core/CMakeLists.txt), for the portable libraries.
set(VMNAV_PORTABLE_OPTIONS
  -Wall -Wextra -Wpedantic -Werror -Wshadow -Wconversion -Wno-sign-conversion
  -fno-exceptions -fno-rtti -ffp-contract=off -fno-math-errno)

add_library(vmnav_wire STATIC
  wire/src/crc8.cpp
  wire/src/wire_format.cpp
  wire/src/command_receiver.cpp
  wire/src/operator_command.cpp)
add_library(vmnav::wire ALIAS vmnav_wire)
target_include_directories(vmnav_wire PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/wire/include)
target_link_libraries(vmnav_wire PUBLIC vmnav::core)
target_compile_options(vmnav_wire PRIVATE ${VMNAV_PORTABLE_OPTIONS})

add_library(vmnav_hal STATIC
  src/executive.cpp
  src/tick_statistics.cpp
  src/can_velocity_sink.cpp
  src/navigation_task.cpp
  src/strings.cpp)
add_library(vmnav::hal ALIAS vmnav_hal)
target_include_directories(vmnav_hal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vmnav_hal PUBLIC vmnav::core vmnav::wire)
target_compile_options(vmnav_hal PRIVATE ${VMNAV_PORTABLE_OPTIONS})

if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_library(vmnav_hal_linux STATIC
    linux/src/monotonic_clock.cpp
    linux/src/realtime.cpp
    linux/src/socketcan_port.cpp
    linux/src/unix_feature_source.cpp
    linux/src/signal_watchdog.cpp
    linux/src/image_path_file.cpp
    linux/src/statistics_report.cpp)
  add_library(vmnav::hal_linux ALIAS vmnav_hal_linux)
  target_include_directories(vmnav_hal_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/linux/include)
  target_link_libraries(vmnav_hal_linux PUBLIC vmnav::hal)
  target_compile_options(vmnav_hal_linux PRIVATE -Wall -Wextra -Wpedantic -Werror -Wshadow)

  add_executable(vmnav-fw app/vmnav_fw_main.cpp)
  target_link_libraries(vmnav-fw PRIVATE vmnav::hal_linux)
  target_compile_options(vmnav-fw PRIVATE -Wall -Wextra -Wpedantic -Werror -Wshadow)
endif()

# Bare-metal board ports (hal/boards/<name>/): startup, linker script, tick source, console.
if(VMNAV_BOARD)
  add_subdirectory(boards/${VMNAV_BOARD})
endif()

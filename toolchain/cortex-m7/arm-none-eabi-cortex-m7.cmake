# CMake toolchain file: bare-metal Cortex-M7 with the double-precision FPU (fpv5-d16,
# hard-float ABI), Debian's arm-none-eabi GCC 12 + newlib. Preset `cortex-m7`.
#
# Flags that matter (PLATFORM.md):
#   -mfloat-abi after -mcpu/-mfpu     otherwise GCC may emit `.fpu softvfp`
#   -ffp-contract=off (core, PUBLIC)  no fused multiply-add: same rounding as the host
#   -nostartfiles                     the board port's startup, not newlib's crt0 (which pulls
#                                     malloc in through atexit)
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR cortex-m7)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_OBJCOPY arm-none-eabi-objcopy CACHE FILEPATH "")
set(CMAKE_SIZE arm-none-eabi-size CACHE FILEPATH "")
# No OS to link a test program against while configuring.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(VMNAV_M7_CPU_FLAGS "-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard")
set(CMAKE_C_FLAGS_INIT "${VMNAV_M7_CPU_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT
    "${VMNAV_M7_CPU_FLAGS} -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit -fstack-usage")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${VMNAV_M7_CPU_FLAGS} -nostartfiles --specs=nano.specs -Wl,--gc-sections")

# Eigen is header-only: use the host's headers and CMake package.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)

# aarch64 Linux (preset aarch64, toolchain/aarch64/): the static vmnav-replay and vmnav-fw of
# build/aarch64/bin (VMNAV_CROSS_AARCH64_BIN) run under qemu-aarch64, checked against the
# host build. Each script prints "SKIP: <why>" and exits 77 when qemu-aarch64 or the
# programs are missing (the preset not built).
set(VMNAV_CROSS_DIR ${CMAKE_CURRENT_LIST_DIR})

# Golden replays of exp1 and exp3, recorded by the host simulator: the aarch64 replay gives
# MATCH and the host's run hash.
if(TARGET vmnav-sim AND TARGET vmnav-replay)
  add_test(NAME cross_aarch64_replay
           COMMAND bash ${VMNAV_CROSS_DIR}/aarch64_replay.sh $<TARGET_FILE:vmnav-sim> $<TARGET_FILE:vmnav-replay>
                   ${VMNAV_CROSS_AARCH64_BIN} ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/aarch64_replay)
  set_tests_properties(cross_aarch64_replay PROPERTIES LABELS "cross;replay" SKIP_RETURN_CODE 77 TIMEOUT 1800)
endif()

# vmnav-fw as a program (exit codes, statistics, SIGUSR1 / SIGTERM) under qemu-aarch64.
if(TARGET test_hal_fw)
  add_test(NAME cross_aarch64_fw_cli
           COMMAND bash ${VMNAV_CROSS_DIR}/aarch64_fw_cli.sh $<TARGET_FILE:test_hal_fw> ${VMNAV_CROSS_AARCH64_BIN}
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(cross_aarch64_fw_cli PROPERTIES LABELS cross SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()

# The VmnavFw.* vcan tests with the aarch64 vmnav-fw (qemu-aarch64 inside user-mode Linux when
# the host has no vcan), then the exp1 closed loop with the native one: both must converge
# exactly the same way. Not run: BusOffMidRun, BusOffBehindAFlood. qemu-user 7.2 rejects every
# SOL_CAN_RAW option (ENOPROTOOPT), so the emulated firmware gets no error frames and cannot see
# bus-off.
if(TARGET test_hal_vcan)
  add_test(NAME hal_vcan_loopback_aarch64
           COMMAND bash ${VMNAV_CROSS_DIR}/aarch64_vcan.sh $<TARGET_FILE:test_hal_vcan> ${VMNAV_CROSS_AARCH64_BIN}
                   ${PROJECT_SOURCE_DIR} "VmnavFw.*-VmnavFw.BusOffMidRunSilencesTheControllerUntilRestart:VmnavFw.BusOffBehindAFloodOfDataFramesIsSeen"
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(hal_vcan_loopback_aarch64 PROPERTIES LABELS "vcan;cross" SKIP_RETURN_CODE 77 TIMEOUT 1800
                       RUN_SERIAL TRUE)
endif()

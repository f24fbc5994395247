# CAN HAL: bus timing, the in-process virtual bus, candump logs, and the SocketCAN port's paths
# that need no CAN bus. The tests on a real vcan0 are in tests/vcan (label vcan).
ff_add_test(NAME can_timing_tests LABELS unit
  SOURCES can_timing_test.cpp
  LIBS ff_canopen_protocol)

ff_add_test(NAME virtual_can_bus_tests LABELS unit
  SOURCES virtual_can_bus_test.cpp
  LIBS ff_hal_virtual_can)

ff_add_test(NAME candump_tests LABELS unit
  SOURCES candump_test.cpp candump_close_test.cpp
  LIBS ff_candump ff_hal_virtual_can)

ff_add_test(NAME socketcan_native_tests LABELS unit
  SOURCES socketcan_native_test.cpp
  LIBS ff_hal_socketcan)

# The slcan (serial-line CAN) codec, and the slcan port over a pty pair and Unix-domain sockets.
ff_add_test(NAME slcan_tests LABELS unit
  SOURCES slcan_test.cpp
  LIBS ff_slcan)

ff_add_test(NAME slcan_port_tests LABELS unit
  SOURCES slcan_port_test.cpp
  LIBS ff_hal_slcan)

# freefloat-sim on an slcan line (--bus slcan:PATH): the test plays the firmware over a Unix socket
# and a pty. Needs the tools.
if(TARGET freefloat-sim)
  ff_add_test(NAME slcan_sim_tests LABELS integration
    SOURCES slcan_sim_test.cpp
    LIBS ff_hal_slcan ff_candump ff_canopen_protocol)
  target_compile_definitions(slcan_sim_tests PRIVATE
    FF_SIM_EXE="$<TARGET_FILE:freefloat-sim>"
    FF_SCENARIO="${PROJECT_SOURCE_DIR}/sim/scenarios/paper.yaml")
  add_dependencies(slcan_sim_tests freefloat-sim)
endif()

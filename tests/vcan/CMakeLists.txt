# SocketCanPort on a real vcan interface (label vcan). Needs vcan0 (FF_VCAN_IF overrides the name):
# it runs inside the vcan runner (tools/vcan), which provides a kernel with CAN support. One ctest
# test for the whole suite, so the runner starts one process.
ff_add_test(NAME socketcan_vcan_tests LABELS vcan WHOLE
  SOURCES socketcan_test.cpp
  LIBS ff_hal_socketcan)

# The paper scenario over vcan0, two processes, against the in-process virtual bus.
ff_add_test(NAME paper_vcan_tests LABELS vcan WHOLE
  SOURCES paper_vcan_test.cpp
  LIBS ff_hal)
target_compile_definitions(paper_vcan_tests PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FF_FREEFLOAT_EXE="$<TARGET_FILE:freefloat>" FF_VCAN_OUTPUT="${CMAKE_BINARY_DIR}/vcan-output")
add_dependencies(paper_vcan_tests freefloat freefloat-fw freefloat-sim)

# The 7-joint arm over vcan0..vcan2 (three classic buses) and FD on vcan0, two processes, against
# the in-process virtual buses.
ff_add_test(NAME buses_vcan_tests LABELS vcan WHOLE
  SOURCES buses_vcan_test.cpp
  LIBS ff_hal)
target_compile_definitions(buses_vcan_tests PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FF_FREEFLOAT_EXE="$<TARGET_FILE:freefloat>" FF_VCAN_OUTPUT="${CMAKE_BINARY_DIR}/vcan-output")
add_dependencies(buses_vcan_tests freefloat freefloat-fw freefloat-sim)

# freefloat-fw --realtime (the hal::rt runtime) over vcan0 against freefloat-sim, 1 s per mode:
# the frame count, both summary.json files, and SCHED_FIFO granted or its warning path.
ff_add_test(NAME realtime_vcan_tests LABELS vcan WHOLE
  SOURCES realtime_vcan_test.cpp
  LIBS ff_hal ff_json)
target_compile_definitions(realtime_vcan_tests PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FF_FW_EXE="$<TARGET_FILE:freefloat-fw>" FF_SIM_EXE="$<TARGET_FILE:freefloat-sim>"
  FF_VCAN_OUTPUT="${CMAKE_BINARY_DIR}/vcan-output")
add_dependencies(realtime_vcan_tests freefloat-fw freefloat-sim)

# A subset of the fault matrix over vcan0 (drive fault with EMCY in both modes, a node that dies,
# NaN navigation), two processes, the faults injected by freefloat-sim.
ff_add_test(NAME fault_vcan_tests LABELS vcan WHOLE
  SOURCES fault_vcan_test.cpp
  LIBS ff_hal ff_json)
target_compile_definitions(fault_vcan_tests PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FF_FREEFLOAT_EXE="$<TARGET_FILE:freefloat>" FF_VCAN_OUTPUT="${CMAKE_BINARY_DIR}/vcan-output")
add_dependencies(fault_vcan_tests freefloat freefloat-fw freefloat-sim)

# An independent CANopen master (python-can, Debian's python3-can; none of the project's code)
# against joint 2 of freefloat-sim --standalone on vcan0: NMT, SDO and its aborts, heartbeat on wall
# time, the CiA 402 power states, TPDO1 per SYNC, the SYNC-loss watchdog (outside_master.py).
# Debian's interpreter, the one python3-can installs into, before any other python3 on PATH.
find_program(FF_DEBIAN_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT FF_DEBIAN_PYTHON3)
  find_program(FF_DEBIAN_PYTHON3 NAMES python3 REQUIRED)
endif()
add_test(NAME outside_master_vcan
  COMMAND ${FF_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/outside_master.py --sim $<TARGET_FILE:freefloat-sim>
          --scenario ${PROJECT_SOURCE_DIR}/sim/scenarios/paper.yaml)
set_tests_properties(outside_master_vcan PROPERTIES LABELS vcan TIMEOUT 120)

# An on-board computer (python-can; frames from CiA 301 and docs/controller-node.md, none of the
# project's code) commanding the controller's own node (node 40) in a two-process run of
# sim/scenarios/paper_obc.yaml (the platform bus on vcan0, the arm bus on vcan1): SDO and RPDO gotos, refusals and their reasons,
# telemetry TPDOs, the injected fault's EMCY, acknowledge, stop, recover, NMT stop and start
# (onboard_computer.py).
add_test(NAME onboard_computer_vcan
  COMMAND ${FF_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/onboard_computer.py --freefloat $<TARGET_FILE:freefloat>
          --scenario ${PROJECT_SOURCE_DIR}/sim/scenarios/paper_obc.yaml --out ${CMAKE_BINARY_DIR}/vcan-output/onboard_computer)
set_tests_properties(onboard_computer_vcan PROPERTIES LABELS vcan TIMEOUT 180)

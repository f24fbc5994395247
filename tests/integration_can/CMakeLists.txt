# The CANopen master (firmware/) against the drive and navigation emulators (sim/) on the
# in-process virtual CAN bus, in lockstep: boot, configure, enable, run, disable, and the start-up
# failures (SDO abort, a drive that never boots), a drive fault in the run and the in-cycle timeline.
ff_add_test(NAME can_master_tests LABELS integration
  SOURCES
    can_master_test.cpp
    ${PROJECT_SOURCE_DIR}/tests/unit/sim/test_robots.cpp
  LIBS ff_firmware ff_emulators ff_hal_virtual_can)
target_include_directories(can_master_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/sim)

# The start-up SDO tables generated for the default layout (sim/buses/generated/) against the
# master's own start-up on the virtual bus with the emulators: transfer for transfer.
ff_add_test(NAME startup_table_tests LABELS integration
  SOURCES startup_table_test.cpp
  LIBS ff_firmware ff_emulators ff_hal_virtual_can)
target_include_directories(startup_table_tests PRIVATE ${PROJECT_SOURCE_DIR}/sim/buses/generated)

# The controller as a CANopen node (firmware/app/bus_node.hpp) commanded by an on-board computer
# endpoint on the in-process virtual bus, with the drive and navigation emulators: gotos by SDO and
# RPDO, refusals, stop and recover, EMCY on a drive fault, the TPDO and heartbeat rates.
ff_add_test(NAME controller_node_tests LABELS integration
  SOURCES
    controller_node_test.cpp
    ${PROJECT_SOURCE_DIR}/tests/unit/sim/test_robots.cpp
  LIBS ff_firmware ff_emulators ff_hal_virtual_can)
target_include_directories(controller_node_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/sim ${PROJECT_SOURCE_DIR}/tests/support)

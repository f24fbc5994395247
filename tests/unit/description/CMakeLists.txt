ff_add_test(NAME description_tests LABELS unit
  SOURCES test_urdf_loader.cpp test_scenario_loader.cpp test_converters.cpp
  LIBS ff_description)
target_compile_definitions(description_tests PRIVATE
  FF_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  FF_ROBOTS_DIR="${PROJECT_SOURCE_DIR}/sim/robots"
  FF_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/sim/scenarios")

# The stored configuration (firmware/app/stored_config, tools/run/stored_config_writer):
# scenario -> bytes -> the firmware's reader, and every way a block is refused.
ff_add_test(NAME stored_config_tests LABELS unit
  SOURCES test_stored_config.cpp
  LIBS ff_runner ff_description ff_firmware)
target_compile_definitions(stored_config_tests PRIVATE FF_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/sim/scenarios"
  FF_STORED_CONFIG_GOLDEN="${PROJECT_SOURCE_DIR}/tests/data/stored_config/paper-velocity.cfg")

# The EDS reader, the EDS files of sim/eds walked through the SDO servers they describe (the
# emulators', the controller node's), and the bus check against the EDS files (tools/description:
# eds.hpp, bus_check.hpp) and its command line (tools/buscheck).
ff_add_test(NAME eds_tests LABELS unit
  SOURCES eds_loader_test.cpp eds_emulator_test.cpp eds_controller_node_test.cpp bus_check_test.cpp
          buscheck_cli_test.cpp
  LIBS ff_description ff_emulators ff_buscheck_cli ff_firmware)
target_include_directories(eds_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/emulators ${PROJECT_SOURCE_DIR}/tools/run/include)
target_compile_definitions(eds_tests PRIVATE FF_EDS_DIR="${PROJECT_SOURCE_DIR}/sim/eds"
  FF_GENERATED_DIR="${PROJECT_SOURCE_DIR}/sim/buses/generated" FF_TEST_FIXTURE_DIR="${PROJECT_SOURCE_DIR}/tests/data")

# The bus layout: the sim/buses files, the loader's errors, the master's bus assignment from it,
# and the per-bus schedule check (tools/description/bus_layout.hpp, tools/run/schedule_check.hpp).
ff_add_test(NAME bus_layout_tests LABELS unit
  SOURCES test_bus_layout.cpp
  LIBS ff_runner ff_description)
target_compile_definitions(bus_layout_tests PRIVATE FF_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/sim/scenarios"
  FF_TEST_FIXTURE_DIR="${PROJECT_SOURCE_DIR}/tests/data")

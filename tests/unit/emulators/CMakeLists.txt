ff_add_test(NAME emulator_tests LABELS unit
  SOURCES
    test_cia402_drive.cpp
    test_navigation_sensor.cpp
    test_bus_plant.cpp
    test_faulty_port.cpp
    ${CMAKE_SOURCE_DIR}/tests/unit/sim/test_robots.cpp
  LIBS ff_emulators)
target_include_directories(emulator_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tests/unit/sim)

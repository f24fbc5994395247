ff_add_test(NAME emulator_tests LABELS unit
  SOURCES
    test_cia402_drive.cpp
    test_navigation_sensor.cpp
    test_navigation_error.cpp
    test_bus_plant.cpp
    test_faulty_port.cpp
    ${CMAKE_SOURCE_DIR}/tests/unit/sim/test_robots.cpp
  LIBS ff_emulators)
target_include_directories(emulator_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tests/unit/sim)

# FaultyPort's per-frame work does not allocate (its own binary: it replaces the allocator).
ff_add_test(NAME faulty_port_no_heap_tests LABELS unit
  SOURCES faulty_port_no_heap_test.cpp
  LIBS ff_emulators)
target_include_directories(faulty_port_no_heap_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)

ff_add_test(NAME firmware_tests LABELS unit
  SOURCES model_test.cpp control_test.cpp executive_test.cpp executive_status_test.cpp fault_test.cpp controller_test.cpp command_test.cpp bus_node_test.cpp ground_protocol_test.cpp
  LIBS ff_firmware ff_hal_sim)
target_include_directories(firmware_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)

# Its own binary: it replaces the allocator.
ff_add_test(NAME no_heap_tests LABELS unit
  SOURCES no_heap_test.cpp
  LIBS ff_firmware ff_hal_sim)
target_include_directories(no_heap_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)

# The RMRC baseline. Its own binary: it replaces the allocator.
ff_add_test(NAME rmrc_tests LABELS unit
  SOURCES rmrc_test.cpp
  LIBS ff_firmware)
target_include_directories(rmrc_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)

# The stored configuration's reader on this CPU (also cross-built: aarch64, big-endian s390x).
ff_add_test(NAME stored_config_reader_tests LABELS unit
  SOURCES stored_config_reader_test.cpp
  LIBS ff_firmware)
target_compile_definitions(stored_config_reader_tests PRIVATE
  FF_STORED_CONFIG_GOLDEN="${PROJECT_SOURCE_DIR}/tests/data/stored_config/paper-velocity.cfg")

# The null-space term of redundant arms. Its own binary: it replaces the allocator.
ff_add_test(NAME null_space_tests LABELS unit
  SOURCES null_space_test.cpp
  LIBS ff_firmware)
target_include_directories(null_space_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)

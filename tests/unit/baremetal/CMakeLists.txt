# The bare-metal port's UART slcan port on the host: hal/baremetal/uart_slcan_port.cpp against a
# software CMSDK UART (fake_cmsdk_uart.cpp defines CmsdkUart's members over a test-controlled
# register model instead of MMIO). The register-level driver itself runs only in the images.
ff_add_test(NAME uart_slcan_port_tests LABELS unit
  SOURCES uart_slcan_port_test.cpp fake_cmsdk_uart.cpp ${PROJECT_SOURCE_DIR}/hal/baremetal/uart_slcan_port.cpp
  LIBS ff_slcan)
target_include_directories(uart_slcan_port_tests PRIVATE ${PROJECT_SOURCE_DIR}/hal/baremetal/include
  ${CMAKE_CURRENT_SOURCE_DIR})

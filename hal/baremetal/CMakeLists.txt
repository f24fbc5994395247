# The bare-metal port (Cortex-M7, toolchain/cortex-m7.cmake): interfaces and drivers only; the
# images that use it are in tools/targets/images/.
#
# ff_hal_baremetal: start-up code and vector table, the C++ runtime stubs (no heap, no unwinder),
# semihosting I/O, the CMSDK timer and a hal::Clock on it. An OBJECT library: the vector table and
# the runtime definitions must be linked whether or not something references them.
add_library(ff_hal_baremetal OBJECT startup.cpp runtime.cpp semihosting.cpp cmsdk_timer.cpp)
target_include_directories(ff_hal_baremetal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ff_hal_baremetal PUBLIC ff_hal PRIVATE ff_warnings ff_firmware_rules)

# ff_hal_baremetal_slcan: the CMSDK APB UART driver (polled) and a hal::CanPort speaking slcan over
# it (ff_slcan's codec).
add_library(ff_hal_baremetal_slcan STATIC cmsdk_uart.cpp uart_slcan_port.cpp)
target_include_directories(ff_hal_baremetal_slcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ff_hal_baremetal_slcan PUBLIC ff_hal ff_slcan PRIVATE ff_warnings ff_firmware_rules)

# The memory map and the budgets (regions) of every image.
set(FF_BAREMETAL_LINKER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld CACHE INTERNAL "")

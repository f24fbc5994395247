# The HAL interfaces: abstract classes only, no implementation, usable from firmware and hosts.
add_library(ff_hal INTERFACE)
target_include_directories(ff_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(ff_hal INTERFACE cxx_std_20)

# In-process port: lockstep connection between the executive and a simulated plant.
add_library(ff_hal_sim INTERFACE)
target_include_directories(ff_hal_sim INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/sim/include)
target_link_libraries(ff_hal_sim INTERFACE ff_hal)

add_subdirectory(canopen)

# The serial-line CAN codec (slcan / Lawicel ASCII): encoder and incremental decoder. Built for
# every target: the bare-metal image reaches its bus through a UART speaking it, the host through
# ff_hal_slcan below.
add_library(ff_slcan STATIC slcan/slcan.cpp)
target_include_directories(ff_slcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/slcan/include)
target_link_libraries(ff_slcan PUBLIC ff_hal PRIVATE ff_warnings ff_firmware_rules)

# A bare-metal target (toolchain/cortex-m7.cmake) has no operating system: its port is
# hal/baremetal (start-up code, linker script, semihosting, timer), and none of the host ports
# below (SocketCAN, threads, files) exist there.
if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
  add_subdirectory(baremetal)
  return()
endif()

# ---- CAN ports ----
# In-process virtual CAN bus: N endpoints, arbitration by identifier, frame timing from
# ff_canopen_protocol's bus timing model. Host/simulation code.
add_library(ff_hal_virtual_can STATIC sim/virtual_can_bus.cpp)
target_include_directories(ff_hal_virtual_can PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/sim/include)
target_link_libraries(ff_hal_virtual_can PUBLIC ff_hal ff_canopen_protocol PRIVATE ff_warnings)

# SocketCAN (Linux CAN_RAW) port. Builds on any Linux (linux-libc-dev headers); needs a kernel with
# CAN support and an interface (can0, vcan0) only at run time.
add_library(ff_hal_socketcan STATIC linux/socketcan_port.cpp)
target_include_directories(ff_hal_socketcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/linux/include)
target_link_libraries(ff_hal_socketcan PUBLIC ff_hal PRIVATE ff_warnings)

# The slcan port: a CanPort over a serial line (tty, pty) or a Unix-domain stream socket (qemu's
# UART of the bare-metal image), with ff_slcan's codec. Host code.
add_library(ff_hal_slcan STATIC linux/slcan_port.cpp)
target_include_directories(ff_hal_slcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/linux/include)
target_link_libraries(ff_hal_slcan PUBLIC ff_hal ff_slcan PRIVATE ff_warnings)

# candump -L log writer/reader and the logging port decorator. Host code.
add_library(ff_candump STATIC log/candump.cpp)
target_include_directories(ff_candump PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/log/include)
target_link_libraries(ff_candump PUBLIC ff_hal PRIVATE ff_warnings)

# ---- Real-time runtime ----
# The periodic task at absolute CLOCK_MONOTONIC deadlines (SCHED_FIFO, mlockall, prefaulted stack,
# affinity, slip policy). Linux code; the firmware reaches it only through the executive's optional
# PhaseObserver. Its instrumentation (cycle statistics, the timing report) and the plant thread's
# link are tools, not part of the port: tools/realtime (ff_rt_tools).
find_package(Threads REQUIRED)
add_library(ff_hal_realtime STATIC linux/realtime.cpp)
target_include_directories(ff_hal_realtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/linux/include)
target_link_libraries(ff_hal_realtime PUBLIC ff_hal Threads::Threads PRIVATE ff_warnings)

# ---- Ground link ----
# The datagram port over UDP (Linux): the ground link's telemetry out and commands in. Host code.
add_library(ff_hal_udp STATIC linux/udp_port.cpp)
target_include_directories(ff_hal_udp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/linux/include)
target_link_libraries(ff_hal_udp PUBLIC ff_hal PRIVATE ff_warnings)

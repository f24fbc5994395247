# A tiny project whose tests labelled `vcan` check run_vcan_tests.sh itself (tools/vcan/selftest.sh
# builds and runs it). Not part of the freefloat build.
cmake_minimum_required(VERSION 3.20)
project(vcan_selftest CXX)
enable_testing()
set(CMAKE_CXX_STANDARD 20)

add_executable(canloop canloop.cpp)
# Every socket call of hal/linux/socketcan_port.cpp, one by one (also cross-built for aarch64 and run
# under qemu-user by tools/targets/aarch64_loop.sh --probe).
add_executable(canprobe canprobe.cpp)
# The project's SocketCanPort itself, with a receive filter.
add_executable(portprobe portprobe.cpp ${CMAKE_CURRENT_SOURCE_DIR}/../../../hal/linux/socketcan_port.cpp)
target_include_directories(portprobe PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../../hal/include
  ${CMAKE_CURRENT_SOURCE_DIR}/../../../hal/linux/include)
# Two CAN_RAW sockets on vcan0: a classic frame and (at MTU 72) a CAN FD frame, sent and received.
add_test(NAME vcan_loopback COMMAND canloop vcan0)
# Each socket call of the SocketCAN port, natively: every one must work (exit 0).
add_test(NAME vcan_probe COMMAND canprobe vcan0)
add_test(NAME vcan_port_filter COMMAND portprobe)
# can-utils' candump receives what cansend sends.
add_test(NAME vcan_canutils COMMAND sh -c
  "candump -n 1 -T 3000 vcan0 > candump.txt & sleep 0.5; cansend vcan0 123#DEADBEEF; wait $!; cat candump.txt; grep -q 'DE AD BE EF' candump.txt")
# The runner's failure paths: a failing test and a hanging one (select them with -R).
add_test(NAME vcan_fail COMMAND sh -c "echo failing on purpose; exit 1")
add_test(NAME vcan_hang COMMAND sleep 100000)
set_tests_properties(vcan_loopback vcan_probe vcan_port_filter vcan_canutils vcan_fail vcan_hang PROPERTIES LABELS vcan)
add_test(NAME not_vcan COMMAND false)  # must never run: it is not labelled vcan

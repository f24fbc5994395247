# The real-time runtime (hal/linux/realtime.*) and the tools beside it (tools/realtime: the cycle
# statistics, the timing report, the plant link). No test asserts how fast anything runs: the loop
# runs on a fake clock, the OS settings on a fake OS (the plant link's bounded-wait test only
# checks that the wait lasted at least its bound).
ff_add_test(NAME realtime_tests LABELS unit
  SOURCES fakes.hpp slip_policy_test.cpp histogram_test.cpp setup_test.cpp stack_prefault_test.cpp
          cycle_log_failure_test.cpp
  LIBS ff_hal_realtime ff_rt_tools ff_json)

# The plant thread's hand-off (PlantLink) and the direct loop with the simulator on it: a binary
# of its own, it links the simulator and the scenario loader (tools/freefloat's ff_rt_direct).
ff_add_test(NAME realtime_plant_tests LABELS unit
  SOURCES fakes.hpp plant_link_test.cpp
  LIBS ff_hal_realtime ff_rt_tools ff_rt_direct)
target_compile_definitions(realtime_plant_tests PRIVATE FF_PAPER_SCENARIO="${PROJECT_SOURCE_DIR}/sim/scenarios/paper.yaml")

# Its own binary: it replaces the allocator (as tests/unit/firmware/no_heap_test.cpp).
ff_add_test(NAME realtime_no_heap_tests LABELS unit
  SOURCES realtime_no_heap_test.cpp
  LIBS ff_hal_realtime ff_rt_tools ff_firmware ff_hal_sim)
target_include_directories(realtime_no_heap_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)

# freefloat-fw --bus direct --realtime end to end, for 0.3 s: it runs (with or without SCHED_FIFO)
# and writes its summary. Nothing about the timing is asserted.
add_test(NAME FreefloatFw.DirectRealtimeRunWritesTheSummary
  COMMAND freefloat-fw ${PROJECT_SOURCE_DIR}/sim/scenarios/paper.yaml --bus direct --realtime --duration 0.3
          --out ${CMAKE_CURRENT_BINARY_DIR}/fw_direct_rt)
set_tests_properties(FreefloatFw.DirectRealtimeRunWritesTheSummary PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "cycles 300, slips [0-9]+.*wrote .*summary.json")

# The ground link over loopback UDP (real sockets, no CAN needed).
ff_add_test(NAME ground_link_tests LABELS unit
  SOURCES ground_link_test.cpp
  LIBS ff_ground_link ff_hal_sim)
target_include_directories(ground_link_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)

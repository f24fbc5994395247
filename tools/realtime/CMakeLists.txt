# Tools beside the real-time runtime (hal/linux/realtime.*, ff_hal_realtime): the per-cycle
# statistics and the timing report (cycle_stats), and the plant thread's link to the loop
# (plant_link, with its SPSC rings). Host code that the HAL does not depend on; built for every
# Linux target, the cross builds included (freefloat-fw, FF_BUILD_FW_APP).
find_package(Threads REQUIRED)
add_library(ff_rt_tools STATIC cycle_stats.cpp plant_link.cpp)
target_include_directories(ff_rt_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ff_rt_tools PUBLIC ff_hal ff_hal_realtime Threads::Threads PRIVATE ff_json ff_warnings)

# The ground link (ground_link): telemetry, events and acknowledgements over UDP, commands in, on a
# thread of its own beside the real-time loop. It carries the controller application's types.
add_library(ff_ground_link STATIC ground_link.cpp)
target_include_directories(ff_ground_link PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ff_ground_link PUBLIC ff_firmware ff_hal_udp Threads::Threads PRIVATE ff_warnings)

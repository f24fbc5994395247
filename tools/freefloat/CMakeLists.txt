find_package(CLI11 REQUIRED)

# The lockstep runner: firmware executive + simulator through the in-process HAL port.
add_library(ff_runner STATIC runner.cpp run_log.cpp setup.cpp fault_telemetry.cpp bus_schedule.cpp bus_run.cpp can_process.cpp sim_process.cpp fw_process.cpp stored_config_writer.cpp)
target_include_directories(ff_runner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ff_runner PUBLIC ff_description ff_canopen_protocol PRIVATE ff_firmware ff_sim ff_emulators ff_hal_sim ff_hal_virtual_can ff_hal_socketcan ff_hal_slcan ff_candump ff_hal_realtime ff_warnings)

add_executable(freefloat main.cpp)
target_link_libraries(freefloat PRIVATE ff_runner CLI11::CLI11 ff_warnings)

# The two processes of a SocketCAN run.
add_executable(freefloat-fw can_process_main.cpp)
target_link_libraries(freefloat-fw PRIVATE ff_runner CLI11::CLI11 ff_warnings)
add_executable(freefloat-sim can_process_main.cpp)
target_compile_definitions(freefloat-sim PRIVATE FF_PROCESS_SIM)
target_link_libraries(freefloat-sim PRIVATE ff_runner CLI11::CLI11 ff_warnings)
add_dependencies(freefloat freefloat-fw freefloat-sim)

# ---- Real time (issue 4) ----
# The firmware loop on the hal::rt runtime against the in-process simulator: freefloat-fw --bus
# direct --realtime, and the jitter benchmark beside cyclictest.
add_library(ff_rt_direct STATIC rt_direct.cpp)
target_include_directories(ff_rt_direct PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ff_rt_direct PUBLIC ff_description ff_hal_realtime PRIVATE ff_runner ff_firmware ff_sim ff_hal_sim ff_warnings)
target_link_libraries(freefloat-fw PRIVATE ff_rt_direct)
target_link_libraries(freefloat-sim PRIVATE ff_rt_direct)  # shares can_process_main.cpp's includes

# freefloat-jitter [--duration S] [--segments K] [--priority P] [--cpu C] [--scenario FILE] --out DIR
add_executable(freefloat-jitter jitter_bench.cpp)
target_compile_definitions(freefloat-jitter PRIVATE
  FF_DEFAULT_SCENARIO="${PROJECT_SOURCE_DIR}/sim/scenarios/paper.yaml"
  FF_JITTER_PLOT="${CMAKE_CURRENT_SOURCE_DIR}/jitter_plot.py")
target_link_libraries(freefloat-jitter PRIVATE ff_rt_direct CLI11::CLI11 ff_warnings)

# ---- The singularity claim (issue 6) ----
# The transpose law (through the executive) beside the RMRC baseline (control::RmrcLaw) in the same
# plant: freefloat-singularity SCENARIO --out DIR.
add_library(ff_singularity STATIC singularity.cpp)
target_include_directories(ff_singularity PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ff_singularity PUBLIC ff_description PRIVATE ff_runner ff_firmware ff_sim ff_hal_sim ff_warnings)
add_executable(freefloat-singularity singularity_main.cpp)
target_link_libraries(freefloat-singularity PRIVATE ff_singularity CLI11::CLI11 ff_warnings)

# The run transports: every way of closing the loop between the controller application
# (firmware/app) and the simulator, and what they share (setup from a scenario, the run log, the
# summary writer, the fault telemetry). Headers: include/ff/tools/run/. The processes of a SocketCAN
# or slcan run, freefloat-fw and freefloat-sim, are built here and placed beside the command line
# (tools/freefloat), which starts them from its own directory.
set(_ff_run_bin ${PROJECT_BINARY_DIR}/tools/freefloat)

# Without the host tools (FF_BUILD_FW_APP, the cross Linux targets): freefloat-fw alone, the
# controller application on SocketCAN from a stored configuration (fw_main.cpp with
# FF_FW_SCENARIOS=0: no scenario loader, no simulator, no urdfdom or yaml-cpp). Its sources include
# nothing of tools/description or sim/ (fault_telemetry.hpp and summary_json.hpp need only
# run_summary.hpp).
if(NOT FF_BUILD_TOOLS)
  add_executable(freefloat-fw fw_main.cpp fw_process.cpp fault_telemetry.cpp summary_json.cpp run_outcome.cpp)
  set_target_properties(freefloat-fw PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${_ff_run_bin})
  target_compile_definitions(freefloat-fw PRIVATE FF_FW_SCENARIOS=0)
  target_include_directories(freefloat-fw PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(freefloat-fw PRIVATE ff_firmware ff_hal_socketcan ff_candump ff_hal_realtime ff_rt_tools
                        ff_json ff_cli ff_warnings)
  # A static executable: qemu-user runs it without the target's sysroot (no -L), and a target
  # computer needs no matching C++ library.
  if(CMAKE_CROSSCOMPILING)
    target_link_options(freefloat-fw PRIVATE -static)
  endif()
  return()
endif()

find_package(CLI11 REQUIRED)

# The lockstep runs: the in-process direct loop, the virtual bus, and the two-process CAN run
# (firmware side, simulator side, the launcher), with their shared setup and outputs.
add_library(ff_runner STATIC runner.cpp run_log.cpp setup.cpp fault_telemetry.cpp summary_json.cpp bus_schedule.cpp schedule_check.cpp
            bus_run.cpp can_process.cpp sim_process.cpp fw_process.cpp stored_config_writer.cpp run_outcome.cpp)
target_include_directories(ff_runner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Its headers name the controller application's and the emulators' types (setup.hpp, fw_process.hpp,
# direct_transport.hpp), so the firmware, the plant and the emulators are part of its interface.
target_link_libraries(ff_runner PUBLIC ff_description ff_canopen_protocol ff_firmware ff_sim ff_emulators ff_hal_sim
                      PRIVATE ff_hal_virtual_can ff_hal_socketcan ff_hal_slcan ff_candump ff_hal_realtime ff_rt_tools ff_json ff_warnings)

# The two processes of a SocketCAN run.
add_executable(freefloat-fw fw_main.cpp)
target_link_libraries(freefloat-fw PRIVATE ff_runner ff_firmware CLI11::CLI11 ff_warnings)
add_executable(freefloat-sim sim_main.cpp sim_standalone.cpp)
target_link_libraries(freefloat-sim PRIVATE ff_runner ff_hal_socketcan ff_hal_realtime CLI11::CLI11 ff_warnings)
set_target_properties(freefloat-fw freefloat-sim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${_ff_run_bin})

# ---- Real time ----
# The firmware loop on the hal::rt runtime against the in-process simulator: freefloat-fw --bus
# direct --realtime, and the jitter benchmark beside cyclictest (tools/bench).
add_library(ff_rt_direct STATIC rt_direct.cpp)
target_include_directories(ff_rt_direct PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ff_rt_direct PUBLIC ff_description ff_hal_realtime ff_rt_tools ff_ground_link PRIVATE ff_runner ff_firmware ff_sim ff_hal_sim ff_warnings)
target_link_libraries(freefloat-fw PRIVATE ff_rt_direct)

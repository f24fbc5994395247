# The bare-metal images (toolchain/cortex-m7.cmake, CMAKE_SYSTEM_NAME Generic), for
# qemu-system-arm -M mps2-an500, each linked with hal/baremetal's start-up code and linker script
# (whose regions are the budgets: 256 KiB flash, 64 KiB static RAM, 16 KiB stack):
#
#   freefloat-replay.elf  (N = 3) the CANopen master and the executive on the recorded frames of a
#                         host run (tools/targets/images/replay_engine.hpp); tools/targets/run_replay.py
#   freefloat-fw.elf      (N = 3) the controller application (ff::app::Controller) on the UART,
#                         speaking slcan to freefloat-sim: processor in the loop; tools/targets/pil.sh
#   freefloat-fw-n7.elf   (N = 7) the same application for the 7-joint arm: linked and size-checked
#   freefloat-frame-bench.elf (N = 7) the executive's outer frame with each null-space term, timed on
#                         a fixed measurement from stored configurations; tools/targets/frame_bench.py
set(_ld ${PROJECT_SOURCE_DIR}/hal/baremetal/mps2_an500.ld)

function(ff_add_image name)
  add_executable(${name} ${ARGN})
  set_target_properties(${name} PROPERTIES SUFFIX .elf LINK_DEPENDS ${_ld})
  target_link_options(${name} PRIVATE -T${_ld} -Wl,-Map=$<TARGET_FILE_DIR:${name}>/${name}.map -Wl,--print-memory-usage)
  target_link_libraries(${name} PRIVATE ff_hal_baremetal ff_warnings ff_firmware_rules)
  # The exit codes every freefloat program shares (tools/run/include/ff/tools/run/exit_code.hpp).
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tools/run/include)
endfunction()

ff_add_image(freefloat-replay replay_main.cpp)
target_include_directories(freefloat-replay PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(freefloat-replay PRIVATE ff_firmware ff_canopen_protocol)

ff_add_image(freefloat-fw fw_main.cpp)
target_compile_definitions(freefloat-fw PRIVATE FF_IMAGE_JOINTS=3)
target_link_libraries(freefloat-fw PRIVATE ff_firmware ff_canopen_protocol ff_hal_baremetal_slcan)

# N = 7 needs the core instantiated for 7 joints (FF_JOINT_COUNTS, the cortex-m7 preset: 3;7).
if(7 IN_LIST FF_JOINT_COUNTS)
  ff_add_image(freefloat-fw-n7 fw_main.cpp)
  target_compile_definitions(freefloat-fw-n7 PRIVATE FF_IMAGE_JOINTS=7)
  target_link_libraries(freefloat-fw-n7 PRIVATE ff_firmware ff_canopen_protocol ff_hal_baremetal_slcan)

  # The host microbench's null-space variants and fixed measurement (tools/bench, header-only), on
  # the in-process lockstep port (ff_hal_sim: no operating system needed).
  ff_add_image(freefloat-frame-bench frame_bench_main.cpp)
  target_include_directories(freefloat-frame-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tools/bench)
  target_link_libraries(freefloat-frame-bench PRIVATE ff_firmware ff_hal_sim)
endif()

# libFuzzer harnesses for every decoder and parser of hostile input: CAN frames into the
# CANopen master and into a drive emulator's NMT slave and SDO server, the CANopen codec, the
# slcan (serial-line CAN) codec, the candump log reader, the scenario YAML, URDF and EDS loaders, and
# the ground link's datagrams into the controller's command intake, and CAN frames into the
# controller's own CANopen node (its SDO server, RPDOs and NMT). Each
# harness checks properties, not only that it does not crash (see the comment at the top of each
# file).
#
#   FF_BUILD_FUZZERS=ON (clang): fuzz_<name>, a libFuzzer binary; tools/ci/fuzz.sh runs each for a
#                               fixed time on tests/fuzz/corpus/<name>.
#   FF_FUZZ_REPLAY=ON:           fuzz_<name>, the harness with replay_main.cpp; ctest runs the corpus
#                               (seeds and the inputs of fixed findings) once (label fuzz).
set(FF_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)

function(ff_add_fuzzer NAME)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${NAME} ${F_SOURCES})
  target_link_libraries(${NAME} PRIVATE ${F_LIBS} ff_warnings)
  target_include_directories(${NAME} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(FF_BUILD_FUZZERS)
    target_link_options(${NAME} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(${NAME} PRIVATE replay_main.cpp)
  endif()
  add_test(NAME ${NAME}.corpus COMMAND ${NAME} ${FF_FUZZ_CORPUS}/${NAME})
  set_tests_properties(${NAME}.corpus PROPERTIES LABELS fuzz)
endfunction()

ff_add_fuzzer(fuzz_canopen_codec SOURCES fuzz_canopen_codec.cpp LIBS ff_canopen_protocol)
ff_add_fuzzer(fuzz_canopen_master SOURCES fuzz_canopen_master.cpp LIBS ff_firmware)
ff_add_fuzzer(fuzz_drive_slave SOURCES fuzz_drive_slave.cpp LIBS ff_emulators)
ff_add_fuzzer(fuzz_candump SOURCES fuzz_candump.cpp LIBS ff_candump)
ff_add_fuzzer(fuzz_slcan SOURCES fuzz_slcan.cpp LIBS ff_slcan)
ff_add_fuzzer(fuzz_scenario_loader SOURCES fuzz_scenario_loader.cpp LIBS ff_description ff_hal)
target_compile_definitions(fuzz_scenario_loader PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
ff_add_fuzzer(fuzz_urdf_loader SOURCES fuzz_urdf_loader.cpp LIBS ff_description ff_hal)
ff_add_fuzzer(fuzz_eds_loader SOURCES fuzz_eds_loader.cpp LIBS ff_description ff_hal)
ff_add_fuzzer(fuzz_ground_command SOURCES fuzz_ground_command.cpp LIBS ff_firmware ff_hal_sim)
target_include_directories(fuzz_ground_command PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
ff_add_fuzzer(fuzz_bus_node SOURCES fuzz_bus_node.cpp LIBS ff_firmware)
add_test(NAME fuzz_urdf_loader.deep_nesting
  COMMAND ${CMAKE_COMMAND} -DHARNESS=$<TARGET_FILE:fuzz_urdf_loader> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/deep.urdf
          -P ${CMAKE_CURRENT_SOURCE_DIR}/deep_xml.cmake)
set_tests_properties(fuzz_urdf_loader.deep_nesting PROPERTIES LABELS fuzz)

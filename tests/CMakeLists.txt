find_package(GTest REQUIRED)
include(GoogleTest)

# ff_add_test(NAME name LABELS l1 [l2...] SOURCES ... LIBS ... [WHOLE])
# One executable per suite; every test case becomes a ctest test carrying the labels. WHOLE makes
# the executable one ctest test instead, for suites whose cases share an expensive fixture (each
# discovered case runs in its own process and would repeat it).
function(ff_add_test)
  cmake_parse_arguments(T "WHOLE" "NAME" "LABELS;SOURCES;LIBS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main ff_warnings)
  if(T_WHOLE)
    add_test(NAME ${T_NAME} COMMAND ${T_NAME})
    set_tests_properties(${T_NAME} PROPERTIES LABELS "${T_LABELS}")
  else()
    gtest_discover_tests(${T_NAME} PROPERTIES LABELS "${T_LABELS}" DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

add_subdirectory(unit/firmware)
add_subdirectory(unit/can)
add_subdirectory(unit/canopen)
add_subdirectory(unit/baremetal)
if(FF_BUILD_TOOLS)
  add_subdirectory(vcan)
  add_subdirectory(unit/sim)
  add_subdirectory(unit/emulators)
  add_subdirectory(unit/description)
  add_subdirectory(integration)
  add_subdirectory(campaign)
  add_subdirectory(integration_can)
  add_subdirectory(unit/realtime)
endif()
# freefloat-fw of a build without the host tools (FF_BUILD_FW_APP: the cross targets, where ctest
# starts it under qemu-user): it runs, takes a stored configuration, and refuses a missing one by
# name. The run itself needs a CAN interface (tools/targets/aarch64_loop.sh).
if(NOT FF_BUILD_TOOLS AND TARGET freefloat-fw)
  add_test(NAME FreefloatFw.StoredConfigBuildShowsItsOptions COMMAND freefloat-fw --help)
  set_tests_properties(FreefloatFw.StoredConfigBuildShowsItsOptions PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "--config")
  add_test(NAME FreefloatFw.MissingConfigurationIsRefusedByName
    COMMAND freefloat-fw --config ${CMAKE_CURRENT_BINARY_DIR}/no-such.cfg --bus vcan0 --duration 1)
  set_tests_properties(FreefloatFw.MissingConfigurationIsRefusedByName PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "no-such.cfg: cannot be read")
endif()

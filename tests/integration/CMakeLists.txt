ff_add_test(NAME model_vs_sim_tests LABELS integration
  SOURCES model_vs_sim_test.cpp
  LIBS ff_firmware ff_sim ff_description)
target_compile_definitions(model_vs_sim_tests PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The paper runs are shared by every case of the suite: one process.
ff_add_test(NAME paper_scenario_tests LABELS integration WHOLE
  SOURCES paper_scenario_test.cpp
  LIBS ff_description ff_runner)
target_compile_definitions(paper_scenario_tests PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# A summary-only run's summary against the full run's, field by field (virtual bus, both inputs).
ff_add_test(NAME summary_only_tests LABELS integration
  SOURCES summary_only_test.cpp
  LIBS ff_description ff_runner)
target_compile_definitions(summary_only_tests PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The null-space terms on the 7-joint arm: the singular path within its limits, the reaction null space.
ff_add_test(NAME redundancy_tests LABELS integration
  SOURCES redundancy_test.cpp
  LIBS ff_description ff_runner)
target_compile_definitions(redundancy_tests PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

ff_add_test(NAME cli_tests LABELS integration
  SOURCES cli_test.cpp
  LIBS ff_description ff_json)
target_compile_definitions(cli_tests PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FF_FREEFLOAT_EXE="$<TARGET_FILE:freefloat>")
add_dependencies(cli_tests freefloat)

ff_add_test(NAME bus_schedule_tests LABELS integration
  SOURCES bus_schedule_test.cpp
  LIBS ff_runner)

# The singularity claim: the three runs are shared by the suite's cases, one process.
ff_add_test(NAME singularity_tests LABELS integration WHOLE
  SOURCES singularity_test.cpp
  LIBS ff_description ff_singularity ff_json)
target_compile_definitions(singularity_tests PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FF_SINGULARITY_EXE="$<TARGET_FILE:freefloat-singularity>")
add_dependencies(singularity_tests freefloat-singularity)

# Every injectable fault in both input modes on the virtual CAN bus, one ctest case each.
ff_add_test(NAME fault_matrix_tests LABELS integration
  SOURCES fault_matrix_test.cpp
  LIBS ff_description ff_runner ff_json)
target_compile_definitions(fault_matrix_tests PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The project's fixed point: the five paper runs of tools/paper.sh, their log.csv and candump.log
# byte for byte equal to the runs recorded when they were first landed (tests/data/paper-logs.sha256).
add_test(NAME paper_logs_unchanged
  COMMAND bash ${PROJECT_SOURCE_DIR}/tools/ci/paper_logs.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/paper-logs)
set_tests_properties(paper_logs_unchanged PROPERTIES LABELS integration)

# The dictionary the ground tools read (docs/dictionary.json) is what freefloat-dictionary writes
# from the firmware's macros: regenerate it (`freefloat-dictionary --out docs/dictionary.json`)
# when a command, channel or event changes.
add_test(NAME dictionary_current
  COMMAND bash -c "$<TARGET_FILE:freefloat-dictionary> | diff -u ${PROJECT_SOURCE_DIR}/docs/dictionary.json - && echo 'docs/dictionary.json is current'")
set_tests_properties(dictionary_current PROPERTIES LABELS unit)

# A check of the source tree (a tools/ci script taking a tree's root): NAME runs it on this tree,
# NAME_catches_violations on a fixture tree of violations, whose summary line must read EXPECT.
function(ff_add_tree_check NAME SCRIPT FIXTURE EXPECT)
  add_test(NAME ${NAME} COMMAND python3 ${PROJECT_SOURCE_DIR}/tools/ci/${SCRIPT} ${PROJECT_SOURCE_DIR})
  add_test(NAME ${NAME}_catches_violations
    COMMAND python3 ${PROJECT_SOURCE_DIR}/tools/ci/${SCRIPT} ${PROJECT_SOURCE_DIR}/tests/data/${FIXTURE})
  set_tests_properties(${NAME}_catches_violations PROPERTIES PASS_REGULAR_EXPRESSION "${EXPECT}")
  set_tests_properties(${NAME} ${NAME}_catches_violations PROPERTIES LABELS unit)
endfunction()

# Who may include and link whom (house_check.py): the fixture has one violation of each kind.
ff_add_tree_check(house_boundaries house_check.py house_bad "house_check: 2 sources, 3 violations")

# Functions over 60 lines in firmware/, hal/, sim/ and tools/ (function_length.py): each needs its
# reason in tools/ci/long_functions.txt. The fixture has one long function without a reason and one
# stale reason.
ff_add_tree_check(function_length function_length.py function_length_bad
                  "1 functions over 60 lines, 1 with a reason, 2 errors")

# freefloat-sim --standalone's options: exit 2 naming the bad option (no CAN needed).
ff_add_test(NAME sim_standalone_cli_tests LABELS integration
  SOURCES sim_standalone_cli_test.cpp)
target_compile_definitions(sim_standalone_cli_tests PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FF_SIM_EXE="$<TARGET_FILE:freefloat-sim>")
add_dependencies(sim_standalone_cli_tests freefloat-sim)

# The 7-joint arm for 0.3 s on three classic buses and on one FD bus, in process.
ff_add_test(NAME bus_runs_tests LABELS integration
  SOURCES bus_runs_test.cpp
  LIBS ff_description ff_runner)
target_compile_definitions(bus_runs_tests PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The 7-joint arm over CAN at 1 kHz (tools/arm7_buses.sh): arm7_reach and arm7_wide in both inputs
# on three classic buses and on one CAN FD bus; fails if a run does not end nominal, a bus's load
# is above 80 % or a cycle's last RPDO is late (tools/plot/bus_runs_table.py).
add_test(NAME arm7_buses
  COMMAND env FF_BUILD=${PROJECT_BINARY_DIR} FF_OUT=${CMAKE_CURRENT_BINARY_DIR}/arm7 bash ${PROJECT_SOURCE_DIR}/tools/arm7_buses.sh)
set_tests_properties(arm7_buses PROPERTIES LABELS integration)

# A scenario flown by a command timeline, both modes, with and without the bus.
ff_add_test(NAME command_run_tests LABELS integration
  SOURCES command_run_test.cpp
  LIBS ff_description ff_runner)
target_compile_definitions(command_run_tests PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The plant dispersions (plant robot, friction, navigation errors, bus jitter) in paper runs,
# direct and on the virtual bus.
ff_add_test(NAME dispersion_run_tests LABELS integration
  SOURCES dispersion_run_test.cpp
  LIBS ff_description ff_runner)
target_compile_definitions(dispersion_run_tests PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

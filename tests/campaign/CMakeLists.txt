# Monte Carlo campaigns (tools/campaign): the pieces (unit) and `freefloat campaign` end to end on
# a small campaign (integration; one process: its cases run campaigns of their own).
ff_add_test(NAME campaign_unit_tests LABELS unit
  SOURCES campaign_unit_test.cpp
  LIBS ff_campaign)
target_compile_definitions(campaign_unit_tests PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

ff_add_test(NAME campaign_tests LABELS integration
  SOURCES campaign_test.cpp
  LIBS ff_description)
target_compile_definitions(campaign_tests PRIVATE FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FF_FREEFLOAT_EXE="$<TARGET_FILE:freefloat>")
add_dependencies(campaign_tests freefloat)

# The Slurm engine against the local one on a real one-node cluster (tools/campaign/slurm_cluster.sh,
# started and stopped by the test): equal reports, equal results. Needs root and Debian's slurm
# packages (tools/test.sh installs them); skipped (77) with the reason where they cannot run.
add_test(NAME slurm_campaign
  COMMAND bash ${PROJECT_SOURCE_DIR}/tests/campaign/slurm_campaign_test.sh $<TARGET_FILE:freefloat>
          ${PROJECT_SOURCE_DIR}/tests/data/campaign/small.yaml ${CMAKE_CURRENT_BINARY_DIR}/slurm_campaign)
set_tests_properties(slurm_campaign PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 600)

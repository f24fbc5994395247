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

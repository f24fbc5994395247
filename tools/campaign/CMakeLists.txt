# ff_campaign: Monte Carlo dispersion campaigns (`freefloat campaign`): the campaign file, the
# plan of draws, the shard engine (forked workers), rerun, the Slurm scripts. The report is
# report.py (matplotlib), which `campaign report` starts.
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
add_library(ff_campaign STATIC campaign.cpp plan.cpp run_edits.cpp results.cpp engine.cpp rerun.cpp slurm.cpp campaign_cli.cpp)
target_include_directories(ff_campaign PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(ff_campaign PRIVATE FF_CAMPAIGN_REPORT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/report.py")
target_link_libraries(ff_campaign PUBLIC ff_runner ff_description CLI11::CLI11 PRIVATE yaml-cpp ff_warnings)

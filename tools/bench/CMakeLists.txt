# Benchmarks: programs that print numbers, not timed tests. Built only when
# their Debian packages are there (libbenchmark-dev, liborocos-kdl-dev, valgrind); tools/bench/run_all.sh
# installs them and runs everything. Host code.
find_package(benchmark QUIET)
find_package(orocos_kdl QUIET)
include(CheckIncludeFileCXX)
check_include_file_cxx(valgrind/callgrind.h FF_HAVE_CALLGRIND_H)

set(_ff_bench_defs FF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# freefloat-microbench: Google Benchmark of the model, the executive's frames and the CANopen cycle,
# for N = 3 and N = 7, with Orocos KDL side by side on the 7-joint chain.
if(benchmark_FOUND)
  add_executable(freefloat-microbench microbench.cpp can_bench.cpp kdl_bench.cpp)
  target_compile_definitions(freefloat-microbench PRIVATE ${_ff_bench_defs})
  if(FF_HAVE_CALLGRIND_H)
    target_compile_definitions(freefloat-microbench PRIVATE FF_HAVE_CALLGRIND=1)
  endif()
  target_link_libraries(freefloat-microbench PRIVATE ff_runner ff_firmware ff_description ff_sim ff_hal_sim
                        benchmark::benchmark ff_warnings)
  if(orocos_kdl_FOUND)
    target_compile_definitions(freefloat-microbench PRIVATE FF_HAVE_KDL=1)
    target_include_directories(freefloat-microbench SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
    target_link_libraries(freefloat-microbench PRIVATE ${orocos_kdl_LIBRARIES})
  else()
    message(STATUS "freefloat-microbench: Orocos KDL not found (liborocos-kdl-dev): built without the KDL comparison")
  endif()
else()
  message(STATUS "freefloat-microbench not built: Google Benchmark not found (libbenchmark-dev)")
endif()

# freefloat-steps: the paper scenario's executive frame by frame, for instruction counts under
# valgrind --tool=callgrind (record natively, replay under callgrind with one dump per step).
add_executable(freefloat-steps steps.cpp)
target_compile_definitions(freefloat-steps PRIVATE ${_ff_bench_defs})
if(FF_HAVE_CALLGRIND_H)
  target_compile_definitions(freefloat-steps PRIVATE FF_HAVE_CALLGRIND=1)
endif()
target_link_libraries(freefloat-steps PRIVATE ff_runner ff_firmware ff_description ff_sim ff_hal_sim ff_warnings)
# Bind every symbol at load time: no lazy binding in the first calls of step() to count.
target_link_options(freefloat-steps PRIVATE LINKER:-z,now)

# freefloat-jitter [--duration S] [--segments K] [--priority P] [--cpu C] [--scenario FILE] --out DIR:
# the firmware loop on the real-time runtime (tools/run/rt_direct.hpp) beside cyclictest.
add_executable(freefloat-jitter jitter_bench.cpp)
target_compile_definitions(freefloat-jitter PRIVATE
  FF_DEFAULT_SCENARIO="${PROJECT_SOURCE_DIR}/sim/scenarios/paper.yaml"
  FF_JITTER_PLOT="${CMAKE_CURRENT_SOURCE_DIR}/jitter_plot.py")
target_link_libraries(freefloat-jitter PRIVATE ff_rt_direct ff_json CLI11::CLI11 ff_warnings)

# freefloat-summary-bench [--reps R] [--bus virtual|direct]: the paper run in one process,
# summary-only (no file) beside the full-log run, both inputs; medians and real-time factors
# (tools/bench/summary_run_bench.sh).
add_executable(freefloat-summary-bench summary_bench.cpp)
target_compile_definitions(freefloat-summary-bench PRIVATE ${_ff_bench_defs})
target_link_libraries(freefloat-summary-bench PRIVATE ff_runner ff_description ff_warnings)

#!/usr/bin/env bash
# Sets up and runs the whole test suite: installs missing Debian packages, builds from scratch in
# build/test (from scratch in a fresh clone, as CI has), runs the unit and integration tests natively
# and the ground display's tests (a real browser, tools/ground/test.sh), the tests labelled vcan on a
# real vcan0 (inside a user-mode Linux kernel when this kernel has no CAN, see tools/vcan/), the
# campaign's Slurm engine on a private one-node cluster (stage slurm, tests/campaign/), and
# then builds the flight-like targets and runs their checks: the
# bare-metal Cortex-M7 image (heap symbols, size budgets, stack, replay under qemu) and the
# cross-built tests on aarch64 and big-endian s390x under qemu-user (tools/targets/).
# The test build is Release with gcc's --coverage: the coverage stage reads firmware/'s coverage
# from what the test, vcan and targets stages ran, without a build of its own (coverage.sh
# --report). It is not build/host, whose binaries the benchmarks time uninstrumented.
# Prints how long each stage took.
export FF_BUILD=${FF_BUILD:-$(cd "$(dirname "$0")/.." && pwd)/build/test}
source "$(dirname "$0")/ci/common.sh"
ff_stage install
ff_install_missing
ff_stage build
ff_build -DCMAKE_CXX_FLAGS=--coverage -DCMAKE_EXE_LINKER_FLAGS=--coverage
find "$FF_BUILD" -name '*.gcda' -delete  # counts from this run only
ff_stage test
ctest --test-dir "$FF_BUILD" --output-on-failure -j "$(nproc)" -LE 'vcan|slurm'
ff_stage ground  # the ground display: the bridge's tests and a real-browser test (headless chromium)
bash "$FF_ROOT/tools/ground/test.sh" "$FF_BUILD"
ff_stage slurm  # the campaign's Slurm engine on a private one-node cluster, against the local engine
ctest --test-dir "$FF_BUILD" --output-on-failure -L slurm
ff_stage vcan
bash "$FF_ROOT/tools/vcan/run_vcan_tests.sh" "$FF_BUILD"
ff_stage targets
FF_HOST_BUILD="$FF_BUILD" bash "$FF_ROOT/tools/targets/ci_targets.sh"
ff_stage static; bash "$FF_ROOT/tools/ci/static.sh"
ff_stage coverage; bash "$FF_ROOT/tools/ci/coverage.sh" --report "$FF_BUILD"
ff_stage sanitizers; bash "$FF_ROOT/tools/ci/sanitizers.sh" asan tsan  # ASan+UBSan suite, TSan on the threads
ff_stage fuzz; bash "$FF_ROOT/tools/ci/fuzz.sh"  # ten libFuzzer harnesses, 5 s each
ff_stage

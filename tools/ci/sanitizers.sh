#!/usr/bin/env bash
# The sanitizer stages of CI, each in its own build directory, built with clang (Debian's clang-14):
#
#   asan  build/asan: AddressSanitizer + UndefinedBehaviorSanitizer (+ LeakSanitizer), every finding
#         fatal (-fno-sanitize-recover=all); builds the test suites, the freefloat tools they run and
#         the fuzz harnesses' corpus replay (FF_FUZZ_REPLAY), then `ctest -LE vcan` (the fuzz corpus
#         included, label fuzz).
#   tsan  build/tsan: ThreadSanitizer on the code with threads: the real-time runtime's suites
#         (slip policy, histograms, SpscRing, CycleLogWriter's thread, set-up), the ground link
#         (its thread and rings, over loopback UDP) and freefloat-fw --bus direct --realtime end
#         to end (the loop plus its log-writer thread).
#   vcan  the vcan suites of build/asan (SocketCAN, the two-process paper runs) under ASan inside
#         the user-mode Linux runner (tools/vcan/); not in CI by default (see
#         docs/notes/hostile-input.md for its time).
#
# Usage: tools/ci/sanitizers.sh [asan] [tsan] [vcan]    (default: asan tsan)
# Environment: FF_ASAN_BUILD, FF_TSAN_BUILD (build directories), FF_JOBS (default: nproc).
# Prints how long each part took.
source "$(dirname "$0")/common.sh"
FF_PACKAGES+=(clang-14 libclang-rt-14-dev llvm-14)  # llvm-14: llvm-symbolizer for the reports

asan_build=${FF_ASAN_BUILD:-$FF_ROOT/build/asan}
tsan_build=${FF_TSAN_BUILD:-$FF_ROOT/build/tsan}
jobs=${FF_JOBS:-$(nproc)}
parts=("$@")
[ ${#parts[@]} -gt 0 ] || parts=(asan tsan)

# Reports go to stderr with a symbolized stack; the first one ends the process with an error.
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1}
if command -v llvm-symbolizer-14 >/dev/null; then
  export ASAN_SYMBOLIZER_PATH=${ASAN_SYMBOLIZER_PATH:-$(command -v llvm-symbolizer-14)}
  export TSAN_OPTIONS="$TSAN_OPTIONS:external_symbolizer_path=$(command -v llvm-symbolizer-14)"
fi

configure() {  # configure DIR SANITIZERS [cmake args...]
  local dir=$1 san=$2
  shift 2
  local launcher=()
  if command -v ccache >/dev/null; then
    launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  fi
  # -O1 with assertions (Eigen's included): the usual sanitizer build, quicker to compile than -O2.
  # Line tables only: the reports' stacks still name file and line, at a fraction of full -g's
  # compile time.
  cmake -S "$FF_ROOT" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -gline-tables-only" -DCMAKE_CXX_COMPILER=clang++-14 \
    "${launcher[@]}" -DFF_SANITIZE="$san" -DFF_EIGEN_NO_MALLOC=OFF "$@" >/dev/null
}

# Every executable the `ctest -LE vcan` run needs: all but the benchmarks and the cross tools.
asan_targets() {
  ninja -C "$asan_build" -t targets all | sed -n 's/^\([A-Za-z0-9_+.-]*\): phony$/\1/p' |
    grep -E '(_tests|^freefloat|^fuzz_)' | grep -vE '^(freefloat-microbench|freefloat-steps|freefloat-jitter|freefloat-coupling)$' |
    grep -vE '_vcan_tests$' | grep -v '^cmake_'
}

run_asan() {
  ff_stage asan-build
  configure "$asan_build" address,undefined -DFF_FUZZ_REPLAY=ON
  # shellcheck disable=SC2046
  cmake --build "$asan_build" -j "$jobs" --target $(asan_targets)
  ff_stage asan-test
  # arm7_buses (twelve 8-11 s runs of the 7-joint arm, the README's measurement) takes minutes
  # under ASan; bus_runs_tests runs the same multi-bus and FD paths for 0.3 s each. Likewise the
  # Redundancy cases (nine 8 s runs of the 7-joint arm, 2.5 min under ASan): the null-space code
  # they run is under ASan in null_space_tests and no_heap_tests (10^4 executive cycles a term).
  ctest --test-dir "$asan_build" --output-on-failure -j "$jobs" -LE 'vcan|slurm' -E '^(arm7_buses|Redundancy\..*)$'
}

run_tsan() {
  ff_stage tsan-build
  configure "$tsan_build" thread -DFF_FUZZ_REPLAY=OFF
  cmake --build "$tsan_build" -j "$jobs" --target realtime_tests ground_link_tests freefloat-fw
  ff_stage tsan-test
  # The suites of the real-time runtime (their own labels may come; by name until then) and the
  # end-to-end real-time run of freefloat-fw.
  ctest --test-dir "$tsan_build" --output-on-failure -j "$jobs" \
    -R '^(SlipPolicy|Histogram|SpscRing|CycleLogWriter|CycleStats|Summary|RealtimeSetup|GroundLink)\.|^FreefloatFw\.'
}

run_vcan() {
  ff_stage asan-vcan
  [ -x "$asan_build/tests/vcan/paper_vcan_tests" ] || cmake --build "$asan_build" -j "$jobs" \
    --target socketcan_vcan_tests paper_vcan_tests freefloat freefloat-fw freefloat-sim
  VCAN_PASS_ENV="ASAN_OPTIONS UBSAN_OPTIONS ASAN_SYMBOLIZER_PATH" \
    bash "$FF_ROOT/tools/vcan/run_vcan_tests.sh" "$asan_build" --timeout 1800
}

ff_stage install
ff_install_missing
for p in "${parts[@]}"; do
  case $p in
    asan) run_asan ;;
    tsan) run_tsan ;;
    vcan) run_vcan ;;
    *) echo "unknown part '$p' (expected asan, tsan or vcan)" >&2; exit 2 ;;
  esac
done
ff_stage

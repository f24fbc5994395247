#!/usr/bin/env bash
# The fuzz stage of CI: builds the libFuzzer harnesses of tests/fuzz with clang-14, ASan and UBSan
# (every finding fatal) in build/fuzz, and runs each for a fixed time on its corpus: the seeds and
# regression inputs kept in tests/fuzz/corpus/<harness>/ (read only) plus a scratch directory in
# build/fuzz/corpus/<harness>/ for what it finds on the way. Prints, per harness, the executions,
# the executions per second, the coverage reached and the corpus size; fails on the first harness
# that finds a crash, a violated property, a leak, a timeout or an out-of-memory, and leaves the
# input in build/fuzz/artifacts/ (reproduce: build/fuzz/tests/fuzz/<harness> <that file>).
#
# Usage: tools/ci/fuzz.sh [HARNESS...]      (default: all nine)
# Environment: FF_FUZZ_SECONDS  time per harness (default 5: about 50 s in all)
#              FF_FUZZ_BUILD    build directory (default build/fuzz)
#              FF_JOBS          build jobs (default: nproc)
source "$(dirname "$0")/common.sh"
FF_PACKAGES+=(clang-14 libclang-rt-14-dev llvm-14)

build=${FF_FUZZ_BUILD:-$FF_ROOT/build/fuzz}
seconds=${FF_FUZZ_SECONDS:-5}
jobs=${FF_JOBS:-$(nproc)}
all=(fuzz_canopen_codec fuzz_canopen_master fuzz_drive_slave fuzz_candump fuzz_slcan fuzz_scenario_loader fuzz_urdf_loader fuzz_eds_loader fuzz_ground_command fuzz_bus_node)
harnesses=("$@")
[ ${#harnesses[@]} -gt 0 ] || harnesses=("${all[@]}")

# Largest input per harness: a few hundred frames; a scenario, a robot or an EDS a few times the
# seeds.
max_len() {
  case $1 in
    fuzz_scenario_loader) echo 8192 ;;
    fuzz_urdf_loader) echo 16384 ;;
    fuzz_eds_loader) echo 32768 ;;
    *) echo 4096 ;;
  esac
}

export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
if command -v llvm-symbolizer-14 >/dev/null; then
  export ASAN_SYMBOLIZER_PATH=${ASAN_SYMBOLIZER_PATH:-$(command -v llvm-symbolizer-14)}
fi

ff_stage install
ff_install_missing
ff_stage fuzz-build
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S "$FF_ROOT" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" -DCMAKE_CXX_COMPILER=clang++-14 \
  "${launcher[@]}" -DFF_BUILD_FUZZERS=ON -DFF_SANITIZE=address,undefined -DFF_BUILD_TESTS=OFF >/dev/null
cmake --build "$build" -j "$jobs" --target "${harnesses[@]}"

ff_stage fuzz-run
mkdir -p "$build/artifacts"
summary=()
status=0
for h in "${harnesses[@]}"; do
  seeds=$FF_ROOT/tests/fuzz/corpus/$h
  work=$build/corpus/$h
  log=$build/$h.log
  mkdir -p "$work"
  rc=0
  # -close_fd_mask=1: the loaders' own prints to stdout stay out of the log; errors stay visible.
  "$build/tests/fuzz/$h" -max_total_time="$seconds" -max_len="$(max_len "$h")" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -close_fd_mask=1 -artifact_prefix="$build/artifacts/$h-" "$work" "$seeds" >"$log" 2>&1 || rc=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov=$(grep -Eo 'cov: [0-9]+' "$log" | tail -1 | cut -d' ' -f2)
  corpus=$(find "$work" "$seeds" -type f | wc -l)
  line=$(printf '%-22s %10s runs %8s/s  cov %6s  corpus %5s' "$h" "${runs:-?}" "${rate:-?}" "${cov:-?}" "$corpus")
  summary+=("$line")
  if [ "$rc" -ne 0 ]; then
    echo "[fuzz] $h FAILED (exit $rc); the end of its log ($log):" >&2
    tail -60 "$log" >&2
    status=1
    break
  fi
done
echo "[fuzz] ${seconds} s per harness:"
printf '[fuzz] %s\n' "${summary[@]}"
ff_stage
exit "$status"

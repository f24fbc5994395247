#!/usr/bin/env bash
# Line and branch coverage of firmware/, measured by gcovr. Prints the per-file table and the
# totals and fails if the line coverage of firmware/ is below FF_COVERAGE_MIN_LINES (default 90 %),
# by tools/ci/coverage_check.py. Every file under firmware/ counts, so new folders (firmware/fault/
# ...) are held to the same threshold without editing this script.
#
#   coverage.sh               its own build directory (build/coverage: Debug, -Og, --coverage), the
#                             unit and integration tests (not vcan) run in it
#   coverage.sh --report DIR  only the report, from the counts in DIR, a build made with --coverage
#                             whose tests have run (CI: tools/test.sh's Release build, after the
#                             test, vcan and targets stages)
# Environment: FF_COVERAGE_BUILD (default build/coverage), FF_COVERAGE_MIN_LINES (default 90),
# FF_JOBS (default nproc). Reports: the build's coverage/{coverage.txt,summary.json,index.html}.
source "$(dirname "$0")/common.sh"
cov=${FF_COVERAGE_BUILD:-$FF_ROOT/build/coverage}
report_only=0
if [ "${1:-}" = "--report" ]; then
  [ -n "${2:-}" ] || { echo "coverage.sh: error: --report needs the build directory" >&2; exit 2; }
  cov=$(cd "$2" && pwd)
  report_only=1
  [ -n "$(find "$cov" -name '*.gcda' -print -quit)" ] ||
    { echo "coverage.sh: error: $cov has no coverage counts (*.gcda): not built with --coverage, or nothing ran" >&2; exit 2; }
elif [ $# -gt 0 ]; then
  echo "usage: coverage.sh [--report BUILD_DIR]" >&2
  exit 2
fi
min=${FF_COVERAGE_MIN_LINES:-90}
jobs=${FF_JOBS:-$(nproc)}
command -v gcovr >/dev/null || { echo "coverage.sh: error: gcovr not found (Debian package gcovr)" >&2; exit 2; }

t0=$(date +%s)
if [ "$report_only" = 0 ]; then
  # No debug information: gcov counts lines from the .gcno notes --coverage writes, not from -g.
  cmake -S "$FF_ROOT" -B "$cov" -G Ninja -DCMAKE_BUILD_TYPE=Debug "-DCMAKE_CXX_FLAGS_DEBUG=-Og" \
    -DFF_EIGEN_NO_MALLOC=OFF -DCMAKE_CXX_FLAGS=--coverage -DCMAKE_EXE_LINKER_FLAGS=--coverage >/dev/null
  # What the unit and integration tests run: the test programs and the tools they start (not the
  # benchmarks, not the vcan suites).
  targets=$(ninja -C "$cov" -t targets all | sed -n 's/^\([A-Za-z0-9_+.-]*\): phony$/\1/p' |
    grep -E '(_tests$|^freefloat|^ff-)' | grep -vE '^(freefloat-microbench|freefloat-steps|freefloat-jitter)$' |
    grep -vE '_vcan_tests$' | grep -v '^cmake_')
  # shellcheck disable=SC2086
  cmake --build "$cov" -j "$jobs" --target $targets
  t1=$(date +%s)
  find "$cov" -name '*.gcda' -delete  # counts from this run only
  ctest --test-dir "$cov" -L 'unit|integration' -LE vcan -j "$jobs" --output-on-failure
fi
t1=${t1:-$t0}
t2=$(date +%s)
report=$cov/coverage
mkdir -p "$report"
# Branches: the ones gcc marks unreachable and the exception edges of host code are not counted
# (the firmware is built with -fno-exceptions and has none).
gcovr --root "$FF_ROOT" --object-directory "$cov" --filter "$FF_ROOT/firmware/" -j "$jobs" \
  --exclude-directories "$cov/CMakeFiles" --exclude-unreachable-branches --exclude-throw-branches \
  --json "$report/coverage.json" --txt "$report/coverage.txt" \
  --json-summary-pretty --json-summary "$report/summary.json" --html-details "$report/index.html"
gcovr --root "$FF_ROOT" --add-tracefile "$report/coverage.json" --branches --txt "$report/branches.txt"
t3=$(date +%s)
cat "$report/coverage.txt" "$report/branches.txt"
rc=0
python3 "$FF_ROOT/tools/ci/coverage_check.py" "$report/summary.json" --min-lines "$min" || rc=$?
echo "[coverage] build $((t1 - t0)) s, tests $((t2 - t1)) s, gcovr $((t3 - t2)) s"
exit "$rc"

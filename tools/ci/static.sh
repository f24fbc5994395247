#!/usr/bin/env bash
# Static analysis of firmware/, hal/ and tools/realtime/: clang-tidy 14 with the checked-in
# .clang-tidy and cppcheck 2.10, on the translation units of the host build's
# compile_commands.json (only a configure is needed, no build). Fails on any finding, except the
# known ones in firmware/executive/ and firmware/canopen/ listed in tools/ci/static_known.txt (see
# docs/notes/static-findings-executive-canopen.md). Prints the time of each tool.
# Environment: FF_BUILD (default build/host), FF_STATIC_OUT (default build/static),
# FF_JOBS (default nproc).
source "$(dirname "$0")/common.sh"
out=${FF_STATIC_OUT:-$FF_ROOT/build/static}
jobs=${FF_JOBS:-$(nproc)}
mkdir -p "$out"
for tool in clang-tidy-14 cppcheck; do
  command -v "$tool" >/dev/null || { echo "static.sh: error: $tool not found (Debian: clang-tidy, cppcheck)" >&2; exit 2; }
done
if [ ! -f "$FF_BUILD/compile_commands.json" ]; then
  cmake -S "$FF_ROOT" -B "$FF_BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_EXPORT_COMPILE_COMMANDS=ON >/dev/null
fi

rc=0
t0=$(date +%s)
python3 "$FF_ROOT/tools/ci/static_check.py" --root "$FF_ROOT" --build "$FF_BUILD" --out "$out" \
  --known "$FF_ROOT/tools/ci/static_known.txt" --jobs "$jobs" || rc=$?
t1=$(date +%s)
echo "[static] clang-tidy $((t1 - t0)) s (exit $rc)"
[ "$rc" -le 1 ] || exit "$rc"

# cppcheck on the same translation units (static_check.py wrote the filtered database). Eigen and
# the C++ library are not analysed (missingIncludeSystem); the project's own headers are.
mkdir -p "$out/cppcheck"
crc=0
cppcheck --project="$out/compile_commands.json" --cppcheck-build-dir="$out/cppcheck" \
  --enable=warning,performance,portability --inline-suppr --error-exitcode=1 --std=c++20 -j "$jobs" -q \
  --template='{file}:{line}:{column}: {severity}: {message} [{id}]' \
  --suppress=missingIncludeSystem 2> "$out/cppcheck.log" || crc=$?
t2=$(date +%s)
sed "s|^$FF_ROOT/||" "$out/cppcheck.log"
echo "[static] cppcheck $((t2 - t1)) s (exit $crc): $(grep -c ': \(error\|warning\|performance\|portability\|style\): ' "$out/cppcheck.log" || true) finding(s)"
if [ "$rc" -ne 0 ] || [ "$crc" -ne 0 ]; then
  echo "static.sh: FAILED (clang-tidy exit $rc, cppcheck exit $crc)" >&2
  exit 1
fi
echo "static.sh: clean"

#!/usr/bin/env bash
# The paper scenario's summary-only run (a Monte Carlo campaign's run: in one process, RunOptions
# out_dir empty, no file) beside the full-log run (log.csv, skeleton.csv, candump.log, telemetry),
# both inputs (torque; velocity with the ideal drive), on the virtual CAN bus by default: REPS
# alternating repetitions of freefloat-summary-bench, then each configuration's median wall time and
# real-time factor. A benchmark that prints numbers, not a timed test.
#   tools/bench/summary_run_bench.sh [REPS [BUS]]      (defaults 15, virtual; BUS: virtual|direct)
# Environment: FF_BUILD (default build/host). Builds freefloat-summary-bench if it is missing or stale.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${FF_BUILD:-$root/build/host}
reps=${1:-15}
bus=${2:-virtual}
[ -f "$build/build.ninja" ] || cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j 2 --target freefloat-summary-bench >/dev/null
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) CPUs"
"$build/tools/bench/freefloat-summary-bench" --reps "$reps" --bus "$bus"

#!/usr/bin/env bash
# The 7-joint arm over CAN at 1 kHz: arm7_reach and arm7_wide, in torque and velocity input, without
# a bus (the reference), on three classic 1 Mbit/s buses (sim/buses/arm7_three_classic.yaml) and on
# one CAN FD bus at 1 / 5 Mbit/s (sim/buses/arm7_fd.yaml), all on the in-process virtual buses.
# Prints every bus's schedule check, each run's per-bus load and in-cycle timeline, and how far each
# CAN run's tracking is from the run without a bus (tools/plot/bus_runs_table.py).
# Runs go to out/arm7/<scenario>-<layout>-<mode>. Uses an existing build (FF_BUILD, default build/host).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${FF_BUILD:-$root/build/host}
out=${FF_OUT:-$root/out/arm7}
ff="$build/tools/freefloat/freefloat"
for layout in arm7_three_classic arm7_fd; do
  for mode in torque velocity; do
    "$ff" busload --bus-file "$root/sim/buses/$layout.yaml" --joints 7 --mode "$mode" | grep -E "^bus [a-z0-9]+: |^average"
  done
done
for scenario in arm7_reach arm7_wide; do
  for mode in torque velocity; do
    "$ff" run "$root/sim/scenarios/$scenario.yaml" --mode "$mode" --bus direct --out "$out/$scenario-direct-$mode" --force >/dev/null
    for layout in arm7_three_classic arm7_fd; do
      "$ff" run "$root/sim/scenarios/$scenario.yaml" --mode "$mode" --bus virtual --bus-file "$root/sim/buses/$layout.yaml" \
        --out "$out/$scenario-$layout-$mode" --force >/dev/null
    done
  done
done
/usr/bin/python3 "$root/tools/plot/bus_runs_table.py" "$out"

#!/usr/bin/env bash
# Runs the five paper runs of tools/paper.sh (no bus: torque, velocity/ideal, velocity/PI; over the
# virtual CAN bus: torque, velocity) with BUILD's freefloat into OUT, and checks every log.csv and
# candump.log against the sha256 sums recorded when the runs were first landed
# (tests/data/paper-logs.sha256). Exits 0 only if every file is equal byte for byte.
#   tools/ci/paper_logs.sh [BUILD [OUT]]     (defaults build/host, BUILD/paper-logs)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build/host}
out=${2:-$build/paper-logs}
ff=$build/tools/freefloat/freefloat
scenario=$root/sim/scenarios/paper.yaml
[ -x "$ff" ] || { echo "paper_logs: error: $ff is not built" >&2; exit 2; }
mkdir -p "$out"
"$ff" run "$scenario" --bus direct --mode torque --out "$out/torque" --force >/dev/null
"$ff" run "$scenario" --bus direct --mode velocity --drive ideal --out "$out/velocity" --force >/dev/null
"$ff" run "$scenario" --bus direct --mode velocity --drive pi --out "$out/pi" --force >/dev/null
"$ff" run "$scenario" --bus virtual --mode torque --out "$out/can-torque" --force >/dev/null
"$ff" run "$scenario" --bus virtual --mode velocity --drive ideal --out "$out/can-velocity" --force >/dev/null
cd "$out"
sha256sum -c "$root/tests/data/paper-logs.sha256"

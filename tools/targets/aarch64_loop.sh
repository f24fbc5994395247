#!/usr/bin/env bash
# The firmware built for aarch64 Linux, under qemu-user, in lockstep over vcan0 against the host's
# simulator: one run of the paper loop with the target's own binary. This kernel has no CAN, so the
# run goes inside Debian's user-mode-linux kernel (tools/vcan/uml_lib.sh, as run_vcan_tests.sh), or
# natively when vcan0 exists or can be created here.
#
# Usage:
#   tools/targets/aarch64_loop.sh --fw FW --sim FREEFLOAT_SIM --scenario YAML --mode torque|velocity
#                                 (--config CFG | --scenario-for-fw) --out DIR
#                                 [--drive ideal|pi] [--duration S] [--compare REF_DIR]
#                                 [--emulator auto|none|PROGRAM] [--timeout S] [--stall S] [--mem SIZE]
#                                 [--force-uml]
#   tools/targets/aarch64_loop.sh --probe PROGRAM [--out DIR] [--emulator ...] [--force-uml]
#
# The run: `FREEFLOAT_SIM YAML --mode M --drive D --bus vcan0 --out DIR --timeout STALL --ready-fd 3`
# starts first; once it has written "ready", the firmware starts:
#   [qemu-aarch64-static] FW --config CFG --bus vcan0 --candump DIR/candump.log --telemetry DIR
#                            --timeout STALL [--duration S]
# or, with --scenario-for-fw (today's freefloat-fw, which takes the scenario):
#   [qemu-aarch64-static] FW YAML --mode M --bus vcan0 --candump ... --telemetry DIR --timeout ...
# The simulator writes DIR/log.csv, skeleton.csv, summary.json; the firmware DIR/candump.log and its
# telemetry. --compare REF_DIR: DIR/log.csv must equal REF_DIR/log.csv byte for byte (a reference
# run of the same scenario and mode: `freefloat run ... --bus virtual` or `--bus vcan0`).
#
# --emulator: auto (default) runs FW under qemu-aarch64-static when it is an aarch64 ELF file (with
# -L /usr/aarch64-linux-gnu when it is dynamically linked) and natively otherwise; none: natively;
# PROGRAM: under that program. --probe PROGRAM runs `PROGRAM vcan0` in the same guest (e.g. the
# socket probe tools/vcan/selftest/canprobe.cpp cross-built for aarch64) and exits with its status.
#
# It never hangs: --stall S (default 20) is the processes' own limit without a frame; --timeout S
# (default 900) bounds the whole run, boot included (the guest's watchdog stops both processes 30 s
# before, and then the UML process tree is killed).
#
# Exit status: 0 the run completed (and equals REF_DIR's); 1 it failed (the message says which
# process, how, and where its output is); 3 it completed but differs from REF_DIR; 124 the guest
# timed out; 125 the guest could not be set up; 2 bad usage.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
LOOP_GUEST=$ROOT/tools/targets/aarch64_loop_guest.sh
# shellcheck source-path=SCRIPTDIR source=../vcan/uml_lib.sh
. "$ROOT/tools/vcan/uml_lib.sh"

log_prefix="[aarch64-loop]"
say() { echo "[aarch64-loop] $*"; }
die() { local code=$1; shift; echo "[aarch64-loop] ERROR: $*" >&2; exit "$code"; }
usage() { sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "$0" >&2; exit 2; }

fw="" sim="" scenario="" mode="" drive="" config="" fw_takes_scenario=0 out="" duration="" compare=""
emulator=auto timeout_s=900 stall=20 mem=1024M force_uml=0 probe=""
ifaces=vcan0
run_dir=""

need() { [ "$2" -ge 2 ] || die 2 "$1 needs a value"; }
while [ $# -gt 0 ]; do
  case $1 in
    --fw) need "$1" $#; fw=$2; shift 2 ;;
    --sim) need "$1" $#; sim=$2; shift 2 ;;
    --scenario) need "$1" $#; scenario=$2; shift 2 ;;
    --mode) need "$1" $#; mode=$2; shift 2 ;;
    --drive) need "$1" $#; drive=$2; shift 2 ;;
    --config) need "$1" $#; config=$2; shift 2 ;;
    --scenario-for-fw) fw_takes_scenario=1; shift ;;
    --out) need "$1" $#; out=$2; shift 2 ;;
    --duration) need "$1" $#; duration=$2; shift 2 ;;
    --compare) need "$1" $#; compare=$2; shift 2 ;;
    --emulator) need "$1" $#; emulator=$2; shift 2 ;;
    --timeout) need "$1" $#; timeout_s=$2; shift 2 ;;
    --stall) need "$1" $#; stall=$2; shift 2 ;;
    --mem) need "$1" $#; mem=$2; shift 2 ;;
    --force-uml) force_uml=1; shift ;;
    --probe) need "$1" $#; probe=$2; shift 2 ;;
    -h|--help) usage ;;
    *) echo "unknown argument: $1" >&2; usage ;;
  esac
done

[[ $timeout_s =~ ^[0-9]+$ && $timeout_s -ge 60 ]] || die 2 "--timeout wants whole seconds >= 60, not '$timeout_s'"
[[ $stall =~ ^[0-9]+$ && $stall -ge 1 && $stall -le 3600 ]] || die 2 "--stall wants whole seconds in [1, 3600], not '$stall'"
abs() { realpath -m -- "$1"; }
exe() {  # exe OPTION PATH: an executable file, as an absolute path (the guest has its own cwd)
  [ -n "$2" ] || die 2 "$1 is required"
  if [ ! -f "$2" ] || [ ! -x "$2" ]; then die 2 "$1 $2: not an executable file"; fi
  abs "$2"
}

# The command that runs FW: empty (natively) or the emulator and its options.
emulator_for() {
  local file=$1 machine
  case $emulator in
    none) return 0 ;;
    auto) ;;
    *) command -v "$emulator" >/dev/null || die 2 "--emulator $emulator: not found"; echo "$emulator"; return 0 ;;
  esac
  # ELF e_machine (bytes 18-19, little-endian): 0xb7 aarch64, 0x3e x86-64.
  machine=$(od -An -tx1 -j18 -N2 "$file" | tr -d ' \n')
  case $machine in
    b700)
      install_missing qemu-user-static
      if LC_ALL=C readelf -l "$file" 2>/dev/null | grep -q 'program interpreter'; then
        echo "qemu-aarch64-static -L /usr/aarch64-linux-gnu"  # a dynamic binary: the target's loader and libraries
      else
        echo "qemu-aarch64-static"
      fi ;;
    3e00) return 0 ;;
    *) die 2 "$file: not an aarch64 or x86-64 ELF file (e_machine bytes '$machine'); give --emulator" ;;
  esac
}

if [ -n "$probe" ]; then
  probe=$(exe --probe "$probe")
  [ -n "$out" ] || out=$(mktemp -d /tmp/aarch64-probe.XXXXXX)
else
  fw=$(exe --fw "$fw")
  sim=$(exe --sim "$sim")
  if [ -z "$scenario" ] || [ ! -f "$scenario" ]; then die 2 "--scenario: '${scenario}' is not a file"; fi
  scenario=$(abs "$scenario")
  [[ $mode == torque || $mode == velocity ]] || die 2 "--mode must be torque or velocity, not '$mode'"
  [[ -z $drive || $drive == ideal || $drive == pi ]] || die 2 "--drive must be ideal or pi, not '$drive'"
  if [ "$fw_takes_scenario" = 1 ]; then
    [ -z "$config" ] || die 2 "give --config CFG or --scenario-for-fw, not both"
  else
    [ -n "$config" ] || die 2 "give --config CFG (freefloat config SCENARIO --mode $mode --out CFG) or --scenario-for-fw"
    [ -f "$config" ] || die 2 "--config $config: not a file"
    config=$(abs "$config")
  fi
  [ -z "$duration" ] || [[ $duration =~ ^[0-9]+([.][0-9]+)?$ ]] || die 2 "--duration wants seconds, not '$duration'"
  if [ -n "$compare" ]; then
    [ -f "$compare/log.csv" ] || die 2 "--compare $compare: no log.csv there"
    compare=$(abs "$compare")
  fi
  [ -n "$out" ] || die 2 "--out DIR is required"
fi
out=$(abs "$out")
mkdir -p "$out" || die 2 "--out $out: cannot be created"
rm -f "$out/log.csv" "$out/candump.log" "$out/loop_status"

# The program the guest runs, with its arguments.
guest_cmd=()
if [ -n "$probe" ]; then
  read -r -a emu <<<"$(emulator_for "$probe")"
  guest_cmd=("${emu[@]}" "$probe" vcan0)
  say "probe: ${guest_cmd[*]}"
else
  read -r -a emu <<<"$(emulator_for "$fw")"
  sim_cmd=("$sim" "$scenario" --mode "$mode" --bus vcan0 --out "$out" --force --timeout "$stall" --ready-fd 3)
  [ -z "$drive" ] || sim_cmd+=(--drive "$drive")
  if [ "$fw_takes_scenario" = 1 ]; then
    fw_cmd=("${emu[@]}" "$fw" "$scenario" --mode "$mode")
  else
    fw_cmd=("${emu[@]}" "$fw" --config "$config")
  fi
  fw_cmd+=(--bus vcan0 --candump "$out/candump.log" --telemetry "$out" --timeout "$stall")
  [ -z "$duration" ] || fw_cmd+=(--duration "$duration")
  # The guest's own watchdog ends 30 s before the host kills the guest, so its message comes first.
  guest_cmd=(/bin/bash "$LOOP_GUEST" --out "$out" --limit $((timeout_s - 30)) --sim-ready 60
             -- "${sim_cmd[@]}" -- "${fw_cmd[@]}")
  say "simulator: ${sim_cmd[*]}"
  say "firmware:  ${fw_cmd[*]}"
fi

t0=$(now)
install_missing iproute2 kmod
if [ "$force_uml" = 0 ] && native_can_ready; then
  say "this kernel has CAN: running natively on $ifaces"
  trap cleanup_native EXIT
  rc=0
  "${guest_cmd[@]}" </dev/null 2>&1 | tee "$out/loop.log" || rc=${PIPESTATUS[0]}
  cleanup_native
  trap - EXIT
else
  cleanup_native
  uml_prepare
  run_dir=$out/uml
  rm -rf "$run_dir"
  mkdir -p "$run_dir"
  uml_write_init "${guest_cmd[0]}" "$out" loop.log "${guest_cmd[@]:1}"
  uml_boot
  cp "$run_dir/loop.log" "$out/loop.log" 2>/dev/null || true
  uml_exit_status
  rc=$guest_status
  cat "$run_dir/loop.log"
  report_times "$uml_t0" "$uml_t_end" run
fi

if [ -n "$probe" ]; then
  say "probe exited with status $rc"
  exit "$rc"
fi
status_line=$(cat "$out/loop_status" 2>/dev/null || echo "FAILED: no loop_status written (see $out/loop.log)")
if [ "$rc" != 0 ] || [ "$status_line" != ok ]; then
  die 1 "$status_line"
fi
[ -s "$out/log.csv" ] || die 1 "both processes exited with 0, but the simulator wrote no $out/log.csv"
say "run completed in $(secs "$t0" "$(now)") s: $out/log.csv ($(wc -l <"$out/log.csv") lines), $out/candump.log"
if [ -n "$compare" ]; then
  if cmp -s "$out/log.csv" "$compare/log.csv"; then
    say "log.csv equals $compare/log.csv byte for byte"
  else
    cmp "$out/log.csv" "$compare/log.csv" >&2 || true
    die 3 "log.csv differs from $compare/log.csv"
  fi
fi
exit 0

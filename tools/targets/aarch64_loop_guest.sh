#!/bin/bash
# The two processes of one lockstep run on a vcan interface, started by tools/targets/aarch64_loop.sh:
# inside the user-mode-linux guest (run by tools/vcan/guest_init.sh, which has created the
# interface), or directly on a host whose kernel has CAN. Not meant to be run by hand.
#
#   aarch64_loop_guest.sh --out DIR --limit S --sim-ready S -- SIM_COMMAND... -- FW_COMMAND...
#
# Starts SIM_COMMAND (freefloat-sim ... --ready-fd 3) with fd 3 on DIR/sim.ready and waits until it
# has written "ready" there (at most --sim-ready seconds), then starts FW_COMMAND (freefloat-fw,
# under qemu-user or natively), and waits for both, at most --limit seconds for the whole run. If
# either exits with a non-zero status the other is stopped (SIGTERM, then SIGKILL). Writes:
#   DIR/sim.log, DIR/fw.log   each process's output
#   DIR/loop_status           "ok", or "FAILED: <what happened>" (one line)
#   DIR/loop_times            epoch seconds: simulator started, ready, firmware started, ended
# Exit status 0 when both exited with 0, else 1.
#
# It polls with bash builtins only: a fork+exec costs ~50 ms in user-mode Linux, whose one CPU the
# lockstep pair needs.
set -u

out="" limit=900 ready_limit=60
while [ $# -gt 0 ]; do
  case $1 in
    --out) out=$2; shift 2 ;;
    --limit) limit=$2; shift 2 ;;
    --sim-ready) ready_limit=$2; shift 2 ;;
    --) shift; break ;;
    *) echo "aarch64_loop_guest.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
sim_cmd=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do sim_cmd+=("$1"); shift; done
[ $# -gt 0 ] && shift
fw_cmd=("$@")
if [ -z "$out" ] || [ ${#sim_cmd[@]} -eq 0 ] || [ ${#fw_cmd[@]} -eq 0 ]; then
  echo "usage: aarch64_loop_guest.sh --out DIR [--limit S] [--sim-ready S] -- SIM_COMMAND... -- FW_COMMAND..." >&2
  exit 2
fi
mkdir -p "$out" || exit 2
rm -f "$out/sim.ready" "$out/loop_status" "$out/loop_times"

log() { echo "[aarch64-loop] $*"; }
# A sleep without a process: read with a timeout on a FIFO nobody writes to (a FIFO, not a
# process substitution: the guest's devtmpfs has no /dev/fd).
nap_fd=""
nap_fifo=$out/.nap.$$
if mkfifo "$nap_fifo" 2>/dev/null; then
  exec {nap_fd}<>"$nap_fifo"
  rm -f "$nap_fifo"
fi
nap() {
  if [ -n "$nap_fd" ]; then read -r -t "$1" -u "$nap_fd" _ || true; else sleep "$1"; fi
}
elapsed() { local t=${EPOCHREALTIME%.*}; echo $((t - start_s)); }
stamp() { echo "$EPOCHREALTIME" >>"$out/loop_times"; }
tail_of() {  # the last 8 lines of a file
  local lines=() first
  mapfile -t lines <"$1"
  first=$(( ${#lines[@]} > 8 ? ${#lines[@]} - 8 : 0 ))
  [ ${#lines[@]} -eq 0 ] || printf '  | %s\n' "${lines[@]:first}"
}
finish() {  # finish STATUS_LINE CODE
  echo "$1" >"$out/loop_status"
  log "$1"
  exit "$2"
}
stop() {  # stop PID: SIGTERM, then SIGKILL after 3 s
  local pid=$1
  kill -0 "$pid" 2>/dev/null || return 0
  kill -TERM "$pid" 2>/dev/null
  for _ in 1 2 3 4 5 6; do
    kill -0 "$pid" 2>/dev/null || break
    nap 0.5
  done
  kill -KILL "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
}
# status_of PID: sets st to its exit status if it has ended (and returns 0), else returns 1.
status_of() {
  kill -0 "$1" 2>/dev/null && return 1
  wait "$1"
  st=$?
  return 0
}

sim_pid="" fw_pid="" fw_status="" sim_status=""
# Whatever ends this script, no process of the run outlives it and the status says why.
on_exit() {
  [ -z "$fw_pid" ] || [ -n "${fw_status:-}" ] || stop "$fw_pid"
  [ -z "$sim_pid" ] || [ -n "${sim_status:-}" ] || stop "$sim_pid"
  [ -s "$out/loop_status" ] || echo "FAILED: the loop script ended unexpectedly (see the loop's log)" >"$out/loop_status"
}
trap on_exit EXIT

start_s=${EPOCHREALTIME%.*}
log "simulator: ${sim_cmd[*]} (fd 3 > $out/sim.ready)"
stamp
"${sim_cmd[@]}" 3>"$out/sim.ready" </dev/null >"$out/sim.log" 2>&1 &
sim_pid=$!

ready=""
while :; do
  [ -s "$out/sim.ready" ] && read -r ready <"$out/sim.ready"
  [ "$ready" = ready ] && break
  if status_of "$sim_pid"; then
    tail_of "$out/sim.log"
    finish "FAILED: freefloat-sim exited with status $st before it was ready (see $out/sim.log)" 1
  fi
  if [ "$(elapsed)" -ge "$ready_limit" ]; then
    stop "$sim_pid"
    tail_of "$out/sim.log"
    finish "FAILED: freefloat-sim was not ready after $ready_limit s (see $out/sim.log)" 1
  fi
  nap 0.05
done
stamp
log "simulator ready after $(elapsed) s; firmware: ${fw_cmd[*]}"
stamp
"${fw_cmd[@]}" </dev/null >"$out/fw.log" 2>&1 &
fw_pid=$!

fw_grace_end=0
while :; do
  if [ -z "$fw_status" ] && status_of "$fw_pid"; then
    fw_status=$st
    stamp
    log "firmware exited with status $fw_status after $(elapsed) s"
    if [ "$fw_status" != 0 ]; then
      stop "$sim_pid"
      tail_of "$out/fw.log"
      finish "FAILED: freefloat-fw exited with status $fw_status (see $out/fw.log)" 1
    fi
  fi
  if [ -z "$sim_status" ] && status_of "$sim_pid"; then
    sim_status=$st
    log "simulator exited with status $sim_status after $(elapsed) s"
    if [ "$sim_status" != 0 ]; then
      stop "$fw_pid"
      tail_of "$out/sim.log"
      finish "FAILED: freefloat-sim exited with status $sim_status (see $out/sim.log)" 1
    fi
    # The simulator ends on the firmware's NMT stop, while the firmware may still be writing its
    # telemetry: give it a while.
    [ -z "$fw_status" ] && fw_grace_end=$(( $(elapsed) + 30 ))
  fi
  if [ -z "$fw_status" ] && [ -n "$sim_status" ] && [ "$(elapsed)" -ge "$fw_grace_end" ]; then
    stop "$fw_pid"
    tail_of "$out/fw.log"
    finish "FAILED: freefloat-sim ended, freefloat-fw was still running 30 s later (see $out/fw.log, $out/sim.log)" 1
  fi
  if [ -n "$fw_status" ] && [ -n "$sim_status" ]; then
    finish "ok" 0
  fi
  if [ "$(elapsed)" -ge "$limit" ]; then
    running=""
    [ -z "$fw_status" ] && running="freefloat-fw"
    [ -z "$sim_status" ] && running="${running:+$running and }freefloat-sim"
    stop "$fw_pid"
    stop "$sim_pid"
    finish "FAILED: timed out after $limit s with $running still running (see $out/fw.log, $out/sim.log)" 1
  fi
  nap 0.2
done

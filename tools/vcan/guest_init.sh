#!/bin/bash
# Runs as PID 1 inside the user-mode-linux guest started by run_vcan_tests.sh. Do not run it on the host.
#
# The generated init script (RUN_DIR/init.sh) execs this with a clean environment (env -i) that holds
# PATH, HOME, the passed-through variables and these:
#   VCAN_RUN_DIR     host directory (seen through hostfs) for this run's files
#   VCAN_BUILD_DIR   the directory the program runs in (the ctest build directory)
#   VCAN_MODULE_DIR  /usr/lib/uml/modules/<version>/kernel
#   VCAN_INTERFACES  interfaces to create, e.g. "vcan0"
#   VCAN_CTEST       the program to run: ctest (run_vcan_tests.sh), or another one
#                    (tools/targets/aarch64_loop.sh runs its loop script)
#   VCAN_LOG_NAME    its output's file name in VCAN_RUN_DIR (default ctest.log)
# and the program's arguments as "$@"; it runs in VCAN_BUILD_DIR.
#
# It writes into VCAN_RUN_DIR:
#   guest.log      what this script did (also on the console)
#   timing         epoch seconds of: init start, setup done, ctest start, ctest end
#   ctest.log      the program's output (VCAN_LOG_NAME)
#   exit_status    the program's exit status (written only once it has run)
#   setup_error    one line saying why the guest could not run ctest (written instead of exit_status)
#
# The root file system is the HOST's, through hostfs, and the guest runs as root: every write lands on
# the host's disk. So this script only mounts things (mounts live in the guest kernel and vanish with
# it) and writes only under VCAN_RUN_DIR, /dev (the guest's own devtmpfs) and what ctest itself writes.
# No `set -e`: as PID 1 it must always reach the power-off at the end, whatever fails.
set -u

run=$VCAN_RUN_DIR

# Every fork+exec costs ~50 ms in UML: these use bash builtins only ($EPOCHREALTIME, printf %()T).
log() {
  local line
  printf -v line '[vcan-guest] %(%T)T.%s %s' -1 "${EPOCHREALTIME#*.}" "$*"
  echo "$line"
  echo "$line" >>"$run/guest.log"
}
stamp() { echo "$EPOCHREALTIME" >>"$run/timing"; }

# Power the guest off. The kernel panics if PID 1 exits, so this must run on every path. hostfs
# caches writes in the guest's page cache and a sysrq power-off does not flush it: sync first.
# shellcheck disable=SC2317  # run by the EXIT trap
power_off() {
  sync
  echo o >/proc/sysrq-trigger 2>/dev/null
  sleep 5  # the power-off runs asynchronously; never fall through to the exit (a kernel panic)
  poweroff -f
}
trap power_off EXIT

fail() {  # fail MESSAGE: record why the tests could not run and stop
  log "ERROR: $*"
  echo "$*" >"$run/setup_error"
  exit 0  # -> power_off
}

stamp

# --- guest-only mounts. Every target is either a kernel file system's usual mount point (which
# shadows, never modifies, the host's directory of that name) or lies inside the guest's devtmpfs.
mount -t proc proc /proc || fail "cannot mount /proc"
mapfile -t mounts </proc/mounts
mounted() { [[ " ${mounts[*]} " == *" $1 "* ]]; }  # mounted DIR (second field of a /proc/mounts line)
mounted /sys || mount -t sysfs sysfs /sys || fail "cannot mount /sys"
# The kernel mounts devtmpfs on /dev (CONFIG_DEVTMPFS_MOUNT). Without it /dev would be the host's
# /dev, and mkdir below would write there: mount our own first.
mounted /dev || mount -t devtmpfs devtmpfs /dev || fail "cannot mount devtmpfs on /dev"
mkdir -p /dev/shm /dev/pts
mount -t tmpfs -o mode=1777 tmpfs /dev/shm || log "warning: no tmpfs on /dev/shm (shm_open will fail)"
mount -t devpts -o mode=620,ptmxmode=666 devpts /dev/pts || log "warning: no devpts on /dev/pts"
# /run on the host holds live sockets and pid files of host services: hide it behind a tmpfs.
mount -t tmpfs -o mode=755 tmpfs /run || log "warning: no tmpfs on /run"
# /tmp stays the host's /tmp (the build directory may well be under it): tests see what they would
# see natively, and anything they leave there stays on the host as it would natively.
ip link set lo up || log "warning: cannot bring up lo"
read -r _ mem_kb _ </proc/meminfo
log "booted: Linux $(</proc/sys/kernel/osrelease), ${mem_kb} kB memory"

# --- CAN modules: modprobe would look in /lib/modules/<uml version>, which the host has not, so load
# them by path, dependencies first.
loaded=" "
while read -r mod _; do loaded+="$mod "; done </proc/modules
for m in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko; do
  name=${m##*/}; name=${name%.ko}
  [[ $loaded == *" ${name//-/_} "* ]] && continue  # built in or already loaded
  f=$VCAN_MODULE_DIR/$m
  [ -e "$f" ] || { for c in "$f".xz "$f".zst "$f".gz; do [ -e "$c" ] && f=$c && break; done; }
  [ -e "$f" ] || fail "module $name failed to load: $VCAN_MODULE_DIR/$m not found"
  insmod "$f" 2>"$run/err" || fail "module $name failed to load: $(<"$run/err")"
done
log "loaded can, can-raw, can-dev, vcan"

for i in $VCAN_INTERFACES; do
  ip link add dev "$i" type vcan 2>"$run/err" || fail "$i could not be created: $(<"$run/err")"
  # CAN FD needs MTU 72; classic-only tests still work if this fails.
  ip link set dev "$i" mtu 72 2>/dev/null || log "warning: cannot set mtu 72 on $i (no CAN FD)"
  ip link set dev "$i" up 2>"$run/err" || fail "$i could not be brought up: $(<"$run/err")"
  log "$i up, mtu $(<"/sys/class/net/$i/mtu")"
done

cd "$VCAN_BUILD_DIR" || fail "cannot cd into $VCAN_BUILD_DIR"
stamp  # setup done
log "running: $VCAN_CTEST $*"
stamp  # ctest start
# Output goes both to the console (the host's console.log, written live, so that a guest that times
# out still shows how far it got) and to ctest.log or VCAN_LOG_NAME (complete, once synced).
"$VCAN_CTEST" "$@" </dev/null 2>&1 | tee "$run/${VCAN_LOG_NAME:-ctest.log}"
rc=${PIPESTATUS[0]}
stamp  # ctest end
log "ctest exited with status $rc"
rm -f "$run/err"
echo "$rc" >"$run/exit_status"
exit 0  # -> power_off

#!/usr/bin/env bash
# A private one-node Slurm cluster on this machine, for the campaign's Slurm tests and for trying
# the campaign's Slurm engine without a real cluster.
#
#   slurm_cluster.sh start DIR    starts munged, slurmctld and slurmd with everything in DIR and
#                                 waits until the node is idle; prints `export SLURM_CONF=...`
#   slurm_cluster.sh stop DIR     cancels the cluster's jobs and stops exactly the daemons that
#                                 start recorded in DIR/pids (SIGTERM, wait, SIGKILL), then checks
#                                 that none of them is left
#   slurm_cluster.sh status DIR   each recorded daemon and whether it runs; sinfo and squeue
#
# Exit codes: 0 done; 1 a daemon failed (the message names it and shows the tail of its log);
# 2 usage; 77 Slurm cannot be run here (a package is missing, or not root), reason on stderr.
#
# What start writes in DIR:
#   slurm.conf, plugstack.conf    the cluster's configuration (clients need SLURM_CONF=DIR/slurm.conf)
#   state/ spool/                 slurmctld's StateSaveLocation and slurmd's SlurmdSpoolDir
#   log/                          slurmctld.log, slurmd.log (and munged.log when munge runs in DIR)
#   run/                          the daemons' pid files
#   munge/                        the private munged: key, socket, pid, seed and log files
#   pids                          one line per started daemon: NAME PID STARTTIME (the process's
#                                 start time in clock ticks, /proc/PID/stat field 22, so that a
#                                 reused pid is never taken for the daemon)
#
# Munge: the cluster runs its own munged, as user munge, with a fresh key and its own socket, and
# slurm.conf points the daemons and the clients at that socket (AuthInfo=socket=...). So it neither
# needs nor disturbs a system munged or /etc/munge/munge.key, and it works on a fresh machine where
# munge was just installed and never started. munged insists that its directories be reachable by
# user munge and not writable by others: when user munge cannot enter DIR (e.g. DIR under /root,
# mode 0700), the munge directory is made under /tmp instead, its path recorded in DIR/munge_dir;
# stop removes it.
#
# Ports: SlurmctldPort and SlurmdPort are two free TCP ports in 10000-30000 (below the ephemeral
# range), never 6817/6818, so a system Slurm can run alongside. The node is NodeName=`hostname -s`
# at 127.0.0.1 with the CPUs, sockets, cores, threads and RealMemory that `slurmd -C` reports; the
# one partition is `ff` (Default=YES).
#
# One CPU per array task, as many tasks at once as the node has CPUs: SelectType=select/cons_tres
# with SelectTypeParameters=CR_CPU. Then a plain `sbatch --array=0-3 --wrap 'sleep 5'` runs two
# tasks at a time on a 2-CPU machine, each with NumCPUs=1 (measured: 4 x sleep 5 in 11.6 s, tasks
# 0,1 together then 2,3 together); `--ntasks=1 --cpus-per-task=1` states the same explicitly and
# gives the same schedule. Without SelectTypeParameters (or with CR_Core_Memory) memory is
# consumable and a job that asks for none is given the whole node's RealMemory, so the tasks run
# one at a time (measured: 23.6 s); there `--mem=100M` or `--mem-per-cpu=100M` restores two at a
# time, the option to add on a real cluster that counts memory. CR_Core also runs two at a time
# here, but on a machine with two threads per core it gives each task a whole core (2 CPUs).
# TaskPlugin=task/none does not bind: a task sees every CPU (nproc prints 2); the one CPU is what
# the scheduler counts, so a task should run one worker (or ask --cpus-per-task=N for N workers).
#
# Scheduling latency: SchedulerParameters=bf_interval=1 lets the backfill scheduler start pending
# jobs within a second; with the default (30 s backfill, event-driven main scheduler) an array of 4
# trivial tasks and a job depending on it took 8.7 s instead of 2.5-3 s.
#
# Finished jobs: there is no accounting storage (AccountingStorageType=accounting_storage/none), so
# sacct does not work; a finished job is visible in `squeue -h -t all -j ID` and `scontrol show job
# ID` (JobState=, ExitCode=) for MinJobAge seconds (FF_SLURM_MIN_JOB_AGE, default 30), then slurmctld
# purges its record and squeue -j answers "Invalid job id specified".
#
# Stop: first scancel of every job (by array job id) while the daemons can still end the steps,
# then slurmd, slurmctld and munged in that order; last, SIGKILL to anything of this cluster that
# outlived its daemon: a slurmstepd holding a socket in DIR/spool, or a process whose environment
# has SLURM_CONF=DIR/slurm.conf and SLURM_JOB_ID (slurmstepd sets both in every job), never this
# script or its callers.
#
# Environment: FF_SLURM_MIN_JOB_AGE (30), FF_SLURM_START_TIMEOUT seconds for the node to be idle
# (60), FF_SLURM_STOP_TIMEOUT seconds between SIGTERM and SIGKILL (15),
# FF_SLURM_SELECT_TYPE_PARAMETERS (CR_CPU).
set -euo pipefail

die() { echo "slurm_cluster: $*" >&2; exit 1; }
skip() { echo "slurm_cluster: SKIP: $*" >&2; exit 77; }
usage() { echo "usage: $0 start|stop|status DIR" >&2; exit 2; }

[ $# -eq 2 ] || usage
cmd=$1

check_installed() {  # exits 77 naming what is missing
  local missing=() c
  for c in munged munge unmunge slurmctld slurmd sbatch squeue sinfo scontrol scancel setpriv; do
    command -v "$c" >/dev/null 2>&1 || missing+=("$c")
  done
  [ ${#missing[@]} -eq 0 ] ||
    skip "not installed: ${missing[*]} (Debian: apt-get install -y slurmctld slurmd slurm-client munge)"
  id munge >/dev/null 2>&1 || skip "there is no user munge (the munge package creates it)"
  [ "$(id -u)" = 0 ] || skip "must run as root: slurmd runs jobs as their users and munged as munge"
}

starttime() {  # starttime PID: the process's start time in clock ticks, empty if it is gone
  local stat
  stat=$(cat "/proc/$1/stat" 2>/dev/null) || return 0
  stat=${stat##*) }  # the fields after the command name, which may hold spaces
  # shellcheck disable=SC2086  # split into the fields
  set -- $stat
  echo "${20}"
}

alive() {  # alive PID STARTTIME: the recorded process still runs (not a reused pid, not a zombie)
  local st t state
  st=$(starttime "$1")
  [ -n "$st" ] && [ "$st" = "$2" ] || return 1
  # Any thread not yet dead counts: a daemon whose main thread has returned shows State Z while
  # its other threads still run.
  for t in /proc/"$1"/task/*/stat; do
    state=$(cat "$t" 2>/dev/null) || continue
    state=${state##*) }
    case ${state%% *} in Z | X) ;; *) return 0 ;; esac
  done
  return 1
}

record() {  # record NAME PIDFILE: appends the daemon's NAME PID STARTTIME to DIR/pids
  local pid="" st i
  for i in $(seq 50); do
    pid=$(cat "$2" 2>/dev/null || true)
    [ -n "$pid" ] && [ -d "/proc/$pid" ] && break
    pid=""
    sleep 0.1
  done
  [ -n "$pid" ] || return 1
  st=$(starttime "$pid")
  [ -n "$st" ] || return 1
  echo "$1 $pid $st" >>"$PIDS"
}

log_tail() {  # log_tail FILE: the last lines of a daemon's log, for an error message
  echo "--- last lines of $1:" >&2
  tail -n 25 "$1" >&2 2>/dev/null || echo "(no log)" >&2
}

listening_ports() {  # every local TCP port in LISTEN state, decimal, one a line
  local f h
  for f in /proc/net/tcp /proc/net/tcp6; do
    [ -r "$f" ] || continue
    awk 'NR > 1 && $4 == "0A" { split($2, a, ":"); print a[2] }' "$f" |
      while read -r h; do echo $((16#$h)); done
  done
}

free_port_pair() {  # prints two consecutive free ports P P+1 in 10000-30000
  local used p i
  used=" $(listening_ports | tr '\n' ' ') "
  p=$((10000 + (RANDOM * 7 + $$) % 19990))
  for i in $(seq 200); do
    if [[ "$used" != *" $p "* && "$used" != *" $((p + 1)) "* ]]; then
      echo "$p $((p + 1))"
      return 0
    fi
    p=$((10000 + (p - 10000 + 37) % 19990))
  done
  return 1
}

node_conf() {  # the node's hardware line from slurmd -C, named NODE, at 127.0.0.1
  local hw
  hw=$(slurmd -C 2>/dev/null | sed -n 's/^NodeName=[^ ]* //p' | head -n1)
  [ -n "$hw" ] || die "slurmd -C printed no node line: $(slurmd -C 2>&1 | head -n3)"
  echo "NodeName=$NODE NodeAddr=127.0.0.1 NodeHostname=$NODE $hw State=UNKNOWN"
}

write_conf() {  # write_conf CTLD_PORT SLURMD_PORT MUNGE_SOCKET
  : >"$DIR/plugstack.conf"
  cat >"$CONF" <<EOF
# Written by slurm_cluster.sh: a private one-node cluster, everything under $DIR.
ClusterName=ff
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$1
SlurmdPort=$2
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$3
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/run/slurmctld.pid
SlurmdPidFile=$DIR/run/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
PlugStackConfig=$DIR/plugstack.conf
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=${FF_SLURM_SELECT_TYPE_PARAMETERS:-CR_CPU}
SchedulerType=sched/backfill
SchedulerParameters=bf_interval=1
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
ReturnToService=2
SlurmdTimeout=60
SlurmctldTimeout=60
InactiveLimit=0
KillWait=5
MinJobAge=${FF_SLURM_MIN_JOB_AGE:-30}
Waittime=0
$(node_conf)
PartitionName=ff Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
}

munge_dir_for() {  # the directory the private munged uses: DIR/munge if user munge can reach it
  local d=$DIR/munge
  mkdir -p "$d"
  chown munge:munge "$d"
  chmod 0755 "$d"
  if setpriv --reuid=munge --regid=munge --clear-groups test -w "$d" 2>/dev/null; then
    echo "$d"
    return
  fi
  rmdir "$d"
  d=$(mktemp -d /tmp/ff-slurm-munge.XXXXXX)
  chown munge:munge "$d"
  chmod 0755 "$d"
  echo "$d" >"$DIR/munge_dir"
  echo "$d"
}

start_munged() {  # start_munged MUNGE_DIR
  local m=$1
  head -c 1024 /dev/urandom >"$m/munge.key"
  chown munge:munge "$m/munge.key"
  chmod 0400 "$m/munge.key"
  if ! setpriv --reuid=munge --regid=munge --clear-groups \
      munged --key-file="$m/munge.key" --socket="$m/munge.socket" --pid-file="$m/munged.pid" \
             --seed-file="$m/munged.seed" --log-file="$m/munged.log" >"$m/munged.out" 2>&1; then
    cat "$m/munged.out" >&2
    log_tail "$m/munged.log"
    fail_start "munged did not start"
  fi
  record munged "$m/munged.pid" || { log_tail "$m/munged.log"; fail_start "munged wrote no pid file"; }
  local i
  for i in $(seq 50); do
    munge -n -S "$m/munge.socket" 2>/dev/null | unmunge -S "$m/munge.socket" >/dev/null 2>&1 && return 0
    sleep 0.1
  done
  log_tail "$m/munged.log"
  fail_start "munged runs but does not answer on $m/munge.socket"
}

start_daemon() {  # start_daemon NAME LOG PIDFILE COMMAND...
  local name=$1 log=$2 pidfile=$3
  shift 3
  if ! "$@" >"$DIR/log/$name.out" 2>&1; then
    cat "$DIR/log/$name.out" >&2
    log_tail "$log"
    fail_start "$name did not start ($*)"
  fi
  record "$name" "$pidfile" || { cat "$DIR/log/$name.out" >&2; log_tail "$log"; fail_start "$name exited at start"; }
}

fail_start() {  # stops what this start began, then fails with the message
  echo "slurm_cluster: $*" >&2
  do_stop >/dev/null 2>&1 || true
  exit 1
}

wait_idle() {
  local timeout=${FF_SLURM_START_TIMEOUT:-60} t0=$SECONDS state="" name
  while [ $((SECONDS - t0)) -lt "$timeout" ]; do
    while read -r name pid st; do
      alive "$pid" "$st" && continue
      case $name in
        munged) log_tail "$(cat "$DIR/munge_dir" 2>/dev/null || echo "$DIR/munge")/munged.log" ;;
        *) log_tail "$DIR/log/$name.log" ;;
      esac
      fail_start "$name (pid $pid) exited while the node came up"
    done <"$PIDS"
    state=$(sinfo -h -n "$NODE" -o %T 2>/dev/null | head -n1 || true)
    [ "$state" = idle ] && return 0
    sleep 0.2
  done
  sinfo -R >&2 2>/dev/null || true
  log_tail "$DIR/log/slurmctld.log"
  log_tail "$DIR/log/slurmd.log"
  fail_start "node $NODE is '${state:-unknown}', not idle, after ${timeout} s"
}

do_start() {
  if [ -f "$PIDS" ]; then
    local name pid st
    while read -r name pid st; do
      alive "$pid" "$st" && die "$name (pid $pid) of a cluster in $DIR still runs; stop it first"
    done <"$PIDS"
  fi
  NODE=$(hostname -s)
  local m ports
  rm -rf "$DIR/state" "$DIR/spool" "$DIR/log" "$DIR/run" "$DIR/munge" "$PIDS"
  [ ! -f "$DIR/munge_dir" ] || { rm -rf "$(cat "$DIR/munge_dir")"; rm -f "$DIR/munge_dir"; }
  mkdir -p "$DIR/state" "$DIR/spool" "$DIR/log" "$DIR/run"
  : >"$PIDS"
  m=$(munge_dir_for)
  ports=$(free_port_pair) || die "no two free TCP ports in 10000-30000"
  write_conf "${ports% *}" "${ports#* }" "$m/munge.socket"
  start_munged "$m"
  start_daemon slurmctld "$DIR/log/slurmctld.log" "$DIR/run/slurmctld.pid" slurmctld -f "$CONF"
  start_daemon slurmd "$DIR/log/slurmd.log" "$DIR/run/slurmd.pid" slurmd -f "$CONF" -N "$NODE"
  wait_idle
  echo "slurm_cluster: node $NODE idle; slurmctld port ${ports% *}, slurmd port ${ports#* }; daemons in $PIDS" >&2
  echo "export SLURM_CONF=$CONF"
}

cancel_jobs() {  # cancels every job of this cluster and waits (briefly) until none is left
  local i
  [ -f "$CONF" ] || return 0
  # By the array's job id (%F): once an array's pending part is cancelled, slurmctld no longer
  # takes its running tasks' own job ids.
  for i in $(squeue -h -o %F 2>/dev/null | sort -u || true); do scancel --quiet "$i" 2>/dev/null || true; done
  for i in $(seq 75); do
    [ -z "$(squeue -h -t PENDING,RUNNING,SUSPENDED,COMPLETING,CONFIGURING -o %A 2>/dev/null || true)" ] &&
      return 0
    sleep 0.2
  done
  echo "slurm_cluster: jobs still in the queue after scancel: $(squeue -h -o '%i:%T' | tr '\n' ' ')" >&2
}

stray_job_processes() {  # processes of this cluster's jobs: SLURM_CONF is this file and SLURM_JOB_ID set
  local p ancestors=" " q=$$
  while [ "$q" -gt 1 ] 2>/dev/null; do  # never this script or what runs it
    ancestors+="$q "
    q=$(awk '/^PPid:/ { print $2 }' "/proc/$q/status" 2>/dev/null || echo 0)
  done
  for p in $(grep -lzxF "SLURM_CONF=$CONF" /proc/[0-9]*/environ 2>/dev/null || true); do
    p=${p%/environ}
    [[ "$ancestors" != *" ${p#/proc/} "* ]] || continue
    grep -qz '^SLURM_JOB_ID=' "$p/environ" 2>/dev/null && echo "${p#/proc/}"
  done
  return 0
}

stray_steps() {  # slurmstepd processes of this cluster: those holding a socket in DIR/spool
  local inodes p fd
  # /proc/net/unix: the inode is field 7, the bound path field 8.
  inodes=" $(awk -v d="$DIR/spool/" 'index($8, d) == 1 { print $7 }' /proc/net/unix | tr '\n' ' ') "
  [ "$inodes" != "  " ] || return 0
  for p in $(grep -lx slurmstepd /proc/[0-9]*/comm 2>/dev/null || true); do
    p=${p%/comm}
    for fd in "$p"/fd/*; do
      fd=$(readlink "$fd" 2>/dev/null) || continue
      case $fd in
        socket:\[*\]) fd=${fd#socket:[}; fd=${fd%]} ;;
        *) continue ;;
      esac
      if [[ "$inodes" == *" $fd "* ]]; then echo "${p#/proc/}"; break; fi
    done
  done
  return 0
}

do_stop() {
  [ -f "$PIDS" ] || { echo "slurm_cluster: nothing recorded in $PIDS; nothing to stop" >&2; return 0; }
  local name pid st left=() i timeout=${FF_SLURM_STOP_TIMEOUT:-15} order
  # Jobs first, while slurmctld and slurmd can still end their steps cleanly.
  if alive_named slurmctld && alive_named slurmd; then cancel_jobs; fi
  # slurmd, then slurmctld, then munged: each stops while the ones it talks to still answer.
  for order in slurmd slurmctld munged; do
    while read -r name pid st; do
      [ "$name" = "$order" ] || continue
      [ "$(starttime "$pid")" = "$st" ] || continue
      kill -TERM "$pid" 2>/dev/null || true
      for i in $(seq $((timeout * 10))); do alive "$pid" "$st" || break; sleep 0.1; done
      if alive "$pid" "$st"; then
        echo "slurm_cluster: $name (pid $pid) ignored SIGTERM for ${timeout} s; SIGKILL" >&2
        kill -KILL "$pid" 2>/dev/null || true
        sleep 0.2
      fi
    done <"$PIDS"
  done
  # What slurmd could not end (a job step or job process left after its daemon went): SIGKILL.
  for pid in $(stray_steps) $(stray_job_processes); do
    echo "slurm_cluster: SIGKILL to leftover $(cat "/proc/$pid/comm" 2>/dev/null) (pid $pid)" >&2
    kill -KILL "$pid" 2>/dev/null || true
  done
  sleep 0.2
  # A daemon that the loop above took for ended but that runs now gets SIGKILL and 3 s more
  # before it counts as left.
  while read -r name pid st; do
    alive "$pid" "$st" || continue
    echo "slurm_cluster: $name (pid $pid) still runs; SIGKILL" >&2
    kill -KILL "$pid" 2>/dev/null || true
    for i in $(seq 30); do alive "$pid" "$st" || break; sleep 0.1; done
    alive "$pid" "$st" && left+=("$name:$pid")
  done <"$PIDS"
  for pid in $(stray_steps) $(stray_job_processes); do
    alive "$pid" "$(starttime "$pid")" && left+=("$(cat "/proc/$pid/comm" 2>/dev/null):$pid")
  done
  [ ${#left[@]} -eq 0 ] || die "still running after stop: ${left[*]}"
  if [ -f "$DIR/munge_dir" ]; then rm -rf "$(cat "$DIR/munge_dir")"; rm -f "$DIR/munge_dir"; fi
  echo "slurm_cluster: stopped: $(awk '{printf "%s%s:%s", (NR > 1 ? " " : ""), $1, $2}' "$PIDS")" >&2
}

alive_named() {  # alive_named NAME: the recorded daemon NAME runs
  local name pid st
  while read -r name pid st; do
    [ "$name" = "$1" ] && alive "$pid" "$st" && return 0
  done <"$PIDS"
  return 1
}

do_status() {
  [ -f "$PIDS" ] || { echo "no cluster recorded in $DIR"; return 1; }
  local name pid st rc=0
  while read -r name pid st; do
    if alive "$pid" "$st"; then echo "$name pid $pid running"; else echo "$name pid $pid not running"; rc=1; fi
  done <"$PIDS"
  echo "SLURM_CONF=$CONF"
  if alive_named slurmctld; then sinfo 2>&1 || true; squeue 2>&1 || true; fi
  return $rc
}

case $cmd in start|stop|status) ;; *) usage ;; esac
if [ "$cmd" = start ]; then
  check_installed
  mkdir -p "$2"
elif [ ! -d "$2" ]; then
  echo "slurm_cluster: no directory $2; no cluster there" >&2
  [ "$cmd" = stop ] && exit 0 || exit 1
fi
DIR=$(cd "$2" && pwd)
CONF=$DIR/slurm.conf
PIDS=$DIR/pids
export SLURM_CONF=$CONF

case $cmd in
  start) do_start ;;
  stop) do_stop ;;
  status) do_status ;;
  *) usage ;;
esac

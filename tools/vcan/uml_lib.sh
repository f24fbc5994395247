# shellcheck shell=bash disable=SC2154  # ifaces, mem, timeout_s, run_dir, say, die: set by the sourcing script
# Shared by run_vcan_tests.sh and tools/targets/aarch64_loop.sh (sourced, not run): a real vcan
# interface, natively when this kernel has CAN, else inside Debian's user-mode-linux kernel booted
# as an ordinary process with the host's / as its root (hostfs), where guest_init.sh (PID 1) loads
# the CAN modules, creates the interfaces and runs one program.
#
# The sourcing script defines say MESSAGE... and die CODE MESSAGE... (its own prefix, also in
# log_prefix), and sets:
#   ifaces       interfaces to create, e.g. "vcan0"
#   mem          guest memory, e.g. 1024M
#   timeout_s    limit for the whole guest run, boot included
#   run_dir      where the guest's files go (console.log, guest.log, timing, exit_status, ...)
# Globals this file keeps: uml_pid, boot_dir, created_native.

UML_LIB_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
GUEST_SCRIPT=$UML_LIB_DIR/guest_init.sh

now() { date +%s.%N; }
secs() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }  # secs START END

# install_missing PACKAGE...: apt-get installs those that are not installed yet.
install_missing() {
  local missing=() p sudo=""
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -gt 0 ] || return 0
  say "installing: ${missing[*]}"
  [ "$(id -u)" = 0 ] || sudo=sudo
  $sudo apt-get update -qq || die 125 "apt-get update failed (needed to install ${missing[*]})"
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null \
    || die 125 "apt-get install ${missing[*]} failed"
}

# --- native ---------------------------------------------------------------------------------------

created_native=()
cleanup_native() {
  local i
  for i in "${created_native[@]}"; do ip link del dev "$i" 2>/dev/null || true; done
  created_native=()
}

# native_can_ready: true if every interface exists (or could be created) and is up.
native_can_ready() {
  local i
  command -v ip >/dev/null || return 1
  for i in $ifaces; do
    if ! ip link show dev "$i" >/dev/null 2>&1; then
      modprobe vcan 2>/dev/null || true
      ip link add dev "$i" type vcan 2>/dev/null || return 1
      created_native+=("$i")
      ip link set dev "$i" mtu 72 2>/dev/null || true
    fi
    ip link set dev "$i" up 2>/dev/null || return 1
  done
}

# --- user-mode-linux ------------------------------------------------------------------------------

uml_pid=""
boot_dir=""
kill_uml() {  # kills the UML process group: the kernel and its helper processes (one per guest mm)
  [ -n "$uml_pid" ] || return 0
  kill -0 -- "-$uml_pid" 2>/dev/null || { uml_pid=""; return 0; }
  kill -TERM -- "-$uml_pid" 2>/dev/null || true

  for _ in 1 2 3 4 5 6 7 8 9 10; do
    kill -0 -- "-$uml_pid" 2>/dev/null || break
    sleep 0.2
  done
  kill -KILL -- "-$uml_pid" 2>/dev/null || true
  wait "$uml_pid" 2>/dev/null || true
  uml_pid=""
}

find_kernel() {
  local k
  if [ -n "${UML_KERNEL:-}" ]; then
    [ -x "$UML_KERNEL" ] || die 125 "user-mode-linux kernel not found at $UML_KERNEL (UML_KERNEL)"
    echo "$UML_KERNEL"; return
  fi
  for k in /usr/bin/linux.uml /usr/bin/linux; do
    [ -x "$k" ] && { echo "$k"; return; }
  done
  die 125 "user-mode-linux kernel not found at /usr/bin/linux.uml or /usr/bin/linux (apt-get install user-mode-linux, or set UML_KERNEL)"
}

# uml_prepare: installs what the guest needs, finds the kernel and its CAN modules. Sets
# uml_kernel, uml_version, uml_moddir.
uml_prepare() {
  install_missing user-mode-linux kmod iproute2 can-utils
  local m
  uml_kernel=$(find_kernel)
  uml_version=$("$uml_kernel" --version 2>/dev/null </dev/null | tail -n 1) || true
  uml_moddir=${UML_MODULES:-/usr/lib/uml/modules/$uml_version/kernel}
  if [ -z "$uml_version" ] || [ ! -d "$uml_moddir" ]; then
    die 125 "CAN modules for $uml_kernel (version '${uml_version:-?}') not found: no $uml_moddir"
  fi
  for m in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko; do
    compgen -G "$uml_moddir/$m*" >/dev/null || die 125 "module $(basename "$m" .ko) failed to load: $uml_moddir/$m not found"
  done
  [ -x /usr/sbin/insmod ] || [ -x /sbin/insmod ] || die 125 "insmod not found (apt-get install kmod)"
}

# q WORD...: the words, shell-quoted, for the generated init script
q() { printf ' %q' "$@"; }

# uml_write_init PROGRAM WORK_DIR LOG_NAME [ARG...]: the init script run_dir/init.sh. A clean
# environment (the host's could hold anything), then guest_init.sh as PID 1, which runs
# PROGRAM ARG... in WORK_DIR with its output in run_dir/LOG_NAME.
uml_write_init() {
  local program=$1 work_dir=$2 log_name=$3 path v
  shift 3
  local envs=()
  path=${PATH:-/usr/local/bin:/usr/bin:/bin}
  for v in /usr/local/sbin /usr/sbin /sbin; do [[ ":$path:" == *":$v:"* ]] || path=$path:$v; done
  envs+=("PATH=$path" "HOME=${HOME:-/root}" "USER=$(id -un)" "LOGNAME=$(id -un)" "TERM=dumb" "SHELL=/bin/bash")
  # Variables that tests may read. Listed by name (not the whole environment): the init script
  # is a file in the build directory, and the host environment may hold things that do not belong there.
  for v in $(compgen -e); do
    case $v in
      CI|LANG|LANGUAGE|LC_*|TZ|CTEST_*|GTEST_*|FF_*|FREEFLOAT_*) envs+=("$v=${!v}") ;;
    esac
  done
  for v in ${VCAN_PASS_ENV:-}; do [ -z "${!v+x}" ] || envs+=("$v=${!v}"); done
  envs+=("VCAN_RUN_DIR=$run_dir" "VCAN_BUILD_DIR=$work_dir" "VCAN_MODULE_DIR=$uml_moddir"
         "VCAN_INTERFACES=$ifaces" "VCAN_CTEST=$program" "VCAN_LOG_NAME=$log_name")
  {
    echo "#!/bin/bash"
    echo "# Generated by tools/vcan/uml_lib.sh for one user-mode-linux run; the kernel runs it as PID 1."
    echo "exec /usr/bin/env -i$(q "${envs[@]}") /bin/bash$(q "$GUEST_SCRIPT" "$@")"
  } >"$run_dir/init.sh"
  chmod 755 "$run_dir/init.sh"
}

# UML keeps its "physical" memory in a deleted file under TMPDIR, else /dev/shm. A small /dev/shm
# (e.g. Docker's 64 MiB) makes the guest die with SIGBUS once it uses more: pick a roomy directory.
pick_uml_tmpdir() {
  local need_kb d
  need_kb=$(numfmt --from=iec "${mem%[bB]}" 2>/dev/null || echo $((1024 * 1024 * 1024)))
  need_kb=$(( need_kb / 1024 + 65536 ))
  for d in ${UML_TMPDIR:-} /dev/shm "${TMPDIR:-/tmp}" /tmp; do
    if [ ! -d "$d" ] || [ ! -w "$d" ]; then continue; fi
    [ "$(df -Pk "$d" | awk 'NR == 2 {print $4}')" -ge "$need_kb" ] 2>/dev/null && { echo "$d"; return; }
  done
  echo /tmp
}

show_console_tail() {
  echo "${log_prefix:-[vcan]} ---- last lines of the guest console ($run_dir/console.log) ----" >&2
  tail -n 30 "$run_dir/console.log" >&2 || true
  echo "${log_prefix:-[vcan]} ----" >&2
}

# uml_boot: boots the kernel on run_dir/init.sh (written by uml_write_init) and waits for it to
# power off, at most timeout_s seconds (then the UML process tree is killed: die 124). Sets
# uml_t0 and uml_t_end (epoch seconds) and uml_rc (the kernel's exit status). Then die 125 if
# the guest could not set up (run_dir/setup_error) or wrote no exit status.
uml_boot() {
  # The kernel command line splits at spaces and the mconsole socket path must fit in 108 bytes, so
  # what goes on it (init=, uml_dir=) lives in a short temporary directory, not the build directory.
  boot_dir=$(mktemp -d /tmp/vcan-uml.XXXXXX)
  cp "$run_dir/init.sh" "$boot_dir/init.sh"

  local umltmp
  umltmp=$(pick_uml_tmpdir)
  say "booting $uml_kernel ($uml_version, mem=$mem) with the host's / as root; timeout ${timeout_s} s"
  trap 'kill_uml; rm -rf "$boot_dir"' EXIT
  trap 'kill_uml; die 130 "interrupted"' INT TERM
  ulimit -c 0  # a kernel panic aborts UML: no core dumps in the build directory
  uml_t0=$(now)
  # setsid: UML and its helper processes get their own process group, which kill_uml kills whole.
  # stdin /dev/null and output to a file: UML never sees (nor puts into raw mode) a terminal, and
  # runs the same with no stdin at all, as in CI. ssl=null: no serial lines, so no host ptys.
  # uml_dir: its pid file and management-console socket go there, not into ~/.uml.
  # pty.legacy_count=0: no BSD ptys, whose set-up is 0.8 s of a 2.2 s boot (Unix98 ptys still work).
  TMPDIR=$umltmp setsid "$uml_kernel" \
    mem="$mem" umid=vcan uml_dir="$boot_dir" \
    root=/dev/root rootfstype=hostfs rootflags=/ rw \
    init="$boot_dir/init.sh" \
    con=null ssl=null con0=null,fd:1 pty.legacy_count=0 \
    </dev/null >"$run_dir/console.log" 2>&1 &
  uml_pid=$!

  uml_rc=0
  while kill -0 "$uml_pid" 2>/dev/null; do
    if [ "$(secs "$uml_t0" "$(now)" | cut -d. -f1)" -ge "$timeout_s" ]; then
      kill_uml
      show_console_tail
      die 124 "guest timed out after $timeout_s s (UML process tree killed; its files are in $run_dir)"
    fi
    sleep 0.2
  done
  wait "$uml_pid" || uml_rc=$?
  # If the kernel process itself died (killed, crashed), its helper processes live on as orphans in
  # its process group: kill whatever is left of the group.
  kill_uml
  uml_t_end=$(now)
  trap - EXIT INT TERM
  rm -rf "$boot_dir"

  if [ -s "$run_dir/setup_error" ]; then
    show_console_tail
    die 125 "$(cat "$run_dir/setup_error")"
  fi
  if [ ! -s "$run_dir/exit_status" ]; then
    show_console_tail
    die 125 "guest ended without writing an exit status (UML exited with status $uml_rc after $(secs "$uml_t0" "$uml_t_end") s; see $run_dir/console.log)"
  fi
}

# uml_exit_status: sets guest_status to the guest program's exit status (run_dir/exit_status).
uml_exit_status() {
  guest_status=$(cat "$run_dir/exit_status")
  [[ $guest_status =~ ^[0-9]+$ ]] || die 125 "guest wrote a malformed exit status '$guest_status'"
}

# report_times T0 T_END [LABEL]: timing holds the guest's epoch seconds: init start, setup done,
# program start, program end. The UML clock starts from the host's, so they compare with the host's
# t0 and t_end.
report_times() {
  local t0=$1 t_end=$2 label=${3:-tests} init setup cstart cend
  { read -r init; read -r setup; read -r cstart; read -r cend; } <"$run_dir/timing" || true
  if [ -n "${cend:-}" ]; then
    say "boot $(secs "$t0" "$init") s, modules + vcan $(secs "$init" "$setup") s," \
        "$label $(secs "$cstart" "$cend") s, power-off $(secs "$cend" "$t_end") s," \
        "total $(secs "$t0" "$t_end") s"
  else
    say "total $(secs "$t0" "$t_end") s"
  fi
}

#!/usr/bin/env bash
# Runs the ctest tests labelled `vcan` of a build directory on a real vcan interface.
#
# Usage: tools/vcan/run_vcan_tests.sh BUILD_DIR [--timeout SECONDS] [--mem SIZE] [--force-uml]
#                                     [-- extra ctest args]
#
#   1. If the running kernel has CAN (vcan0 exists, or `modprobe vcan` + `ip link add` work), ctest
#      runs here, natively.
#   2. Otherwise (as in CI: its kernel has no CAN) it boots Debian's user-mode-linux kernel as an
#      ordinary process, with the host's root file system as its root (hostfs), loads the CAN modules,
#      creates vcan0 and runs the same ctest command inside it (tools/vcan/guest_init.sh).
#
# It prints ctest's output and exits with ctest's status, or with
#   124  the guest timed out (the whole UML process tree is killed),
#   125  the tests could not be run (kernel or module missing, vcan0 not created, guest died, ...),
#     2  bad usage.
#
# Options:
#   --timeout SECONDS  limit for the whole guest run, boot included (default 600)
#   --mem SIZE         guest memory (default 1024M)
#   --force-uml        use user-mode-linux even if this kernel has CAN
# Environment:
#   UML_KERNEL         the UML kernel binary (default /usr/bin/linux.uml, else /usr/bin/linux)
#   UML_MODULES        its modules' kernel/ directory (default /usr/lib/uml/modules/VERSION/kernel)
#   VCAN_INTERFACES    interfaces to create (default "vcan0 vcan1 vcan2": the three-bus runs)
#   VCAN_PASS_ENV      more variable names to pass into the guest; always passed when set: CI, LANG,
#                      LC_*, TZ, CTEST_*, GTEST_*, FF_*, FREEFLOAT_*
#
# The guest's files (console.log, guest.log, ctest.log, timing, exit_status) are kept in
# BUILD_DIR/vcan-uml/ for inspection.
set -euo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source-path=SCRIPTDIR source=uml_lib.sh
. "$HERE/uml_lib.sh"

timeout_s=600
mem=1024M
force_uml=0
build_dir=""
ctest_extra=()
ifaces=${VCAN_INTERFACES:-vcan0 vcan1 vcan2}
run_dir=""
log_prefix="[vcan]"

say() { echo "[vcan] $*"; }
die() { local code=$1; shift; echo "[vcan] ERROR: $*" >&2; exit "$code"; }
usage() { sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "$0" >&2; exit 2; }

parse_args() {
  while [ $# -gt 0 ]; do
    case $1 in
      --timeout) [ $# -ge 2 ] || usage; timeout_s=$2; shift 2 ;;
      --timeout=*) timeout_s=${1#*=}; shift ;;
      --mem) [ $# -ge 2 ] || usage; mem=$2; shift 2 ;;
      --mem=*) mem=${1#*=}; shift ;;
      --force-uml) force_uml=1; shift ;;
      -h|--help) usage ;;
      --) shift; ctest_extra=("$@"); break ;;
      -*) echo "unknown option: $1" >&2; usage ;;
      *) [ -z "$build_dir" ] || usage; build_dir=$1; shift ;;
    esac
  done
  [ -n "$build_dir" ] || usage
  [[ $timeout_s =~ ^[0-9]+$ && $timeout_s -gt 0 ]] || die 2 "--timeout wants a positive number of seconds, not '$timeout_s'"
  [ -d "$build_dir" ] || die 2 "build directory $build_dir does not exist"
  build_dir=$(cd "$build_dir" && pwd -P)  # absolute: the guest sees the same paths, but has its own cwd
  [ -f "$build_dir/CTestTestfile.cmake" ] || die 2 "$build_dir has no CTestTestfile.cmake (not a configured build directory)"
}

# ctest of the CMake that configured the build, else the one on PATH.
find_ctest() {
  local c
  c=$(sed -n 's/^CMAKE_CTEST_COMMAND:INTERNAL=//p' "$build_dir/CMakeCache.txt" 2>/dev/null || true)
  [ -n "$c" ] && [ -x "$c" ] || c=$(command -v ctest || true)
  [ -n "$c" ] || die 125 "ctest not found (install cmake)"
  echo "$c"
}

# --- 1. native ------------------------------------------------------------------------------------

run_native() {
  say "this kernel has CAN: running natively on $ifaces"
  local t0 rc=0 ctest
  ctest=$(find_ctest)
  t0=$(now)
  "$ctest" --test-dir "$build_dir" -L vcan --output-on-failure "${ctest_extra[@]}" </dev/null || rc=$?
  say "tests took $(secs "$t0" "$(now)") s (native); ctest exit status $rc"
  exit "$rc"
}

# --- 2. user-mode-linux ---------------------------------------------------------------------------

run_uml() {
  uml_prepare
  local ctest
  ctest=$(find_ctest)
  run_dir=$build_dir/vcan-uml
  rm -rf "$run_dir"
  mkdir -p "$run_dir"
  uml_write_init "$ctest" "$build_dir" ctest.log --test-dir "$build_dir" -L vcan --output-on-failure "${ctest_extra[@]}"
  uml_boot
  cat "$run_dir/ctest.log"
  uml_exit_status
  report_times "$uml_t0" "$uml_t_end"
  say "ctest exit status $guest_status (user-mode-linux)"
  exit "$guest_status"
}

main() {
  parse_args "$@"
  install_missing iproute2 kmod  # ip and modprobe, for the native check
  if [ "$force_uml" = 0 ] && native_can_ready; then
    trap cleanup_native EXIT
    run_native
  fi
  cleanup_native
  run_uml
}

main "$@"

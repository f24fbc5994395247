#!/usr/bin/env bash
# The ground display: installs what is missing (Debian's nodejs and npm, then npm ci in
# tools/ground), starts the bridge and prints the display's URL; with --run SCENARIO also starts a
# real-time freefloat-fw run wired to it. Ctrl-C stops both.
#
#   tools/ground.sh [--run SCENARIO [--inject-invalid-at S] [--duration S] [--telemetry-rate HZ]]
#                   [--history DIR] [--http HOST:PORT] [--udp HOST:PORT] [--controller HOST:PORT]
#                   [--build DIR] [--dictionary FILE] [-- FREEFLOAT-FW OPTIONS...]
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
ground="$root/tools/ground"

usage() {
  cat <<EOF
usage: tools/ground.sh [options]
  --run SCENARIO          also start freefloat-fw SCENARIO --bus direct --realtime --ground (the bridge)
  --inject-invalid-at S   with --run: one invalid measurement at S s (a degraded run to acknowledge)
  --duration S            with --run: seconds of the run (default: the scenario's)
  --telemetry-rate HZ     with --run: telemetry datagrams per second (default 50)
  --history DIR           serve a run's telemetry.csv/log.csv/events.csv/commands.csv as history
                          (freefloat run SCENARIO --out DIR)
  --http HOST:PORT        the display, loopback only (default 127.0.0.1:8090)
  --udp HOST:PORT         where telemetry arrives (default 127.0.0.1:5700)
  --controller HOST:PORT  the controller's command port (default: where its telemetry comes from)
  --build DIR             the build holding freefloat-fw and freefloat-dictionary (default build/host)
  --dictionary FILE       default docs/dictionary.json (generated with freefloat-dictionary if missing)
  -- OPTIONS...           with --run: more options for freefloat-fw (e.g. -- --plant thread)
  -h, --help              this text
Then open the printed URL in a browser on this machine.
EOF
}

die() { echo "tools/ground.sh: error: $*" >&2; exit 2; }

run_scenario="" inject="" duration="" rate="" build="$root/build/host" dictionary="$root/docs/dictionary.json"
bridge_args=()
fw_extra=()
while [ $# -gt 0 ]; do
  need() { [ $# -ge 2 ] || die "$1 needs a value (see --help)"; }
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --run) need "$@"; run_scenario=$2; shift 2 ;;
    --inject-invalid-at) need "$@"; inject=$2; shift 2 ;;
    --duration) need "$@"; duration=$2; shift 2 ;;
    --telemetry-rate) need "$@"; rate=$2; shift 2 ;;
    --history|--http|--udp|--controller) need "$@"; bridge_args+=("$1" "$2"); shift 2 ;;
    --build) need "$@"; build=$2; shift 2 ;;
    --dictionary) need "$@"; dictionary=$2; shift 2 ;;
    --) shift; fw_extra=("$@"); break ;;
    *) usage >&2; die "unknown argument $1" ;;
  esac
done
if [ -z "$run_scenario" ] && { [ -n "$inject" ] || [ -n "$duration" ] || [ -n "$rate" ] || [ ${#fw_extra[@]} -gt 0 ]; }; then
  die "--inject-invalid-at, --duration, --telemetry-rate and -- OPTIONS need --run SCENARIO"
fi

# Node and npm from Debian if missing; then the display's packages (puppeteer-core never
# downloads a browser here: the test uses Debian's chromium).
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "tools/ground.sh: installing nodejs and npm (Debian)"
  sudo=""; [ "$(id -u)" = 0 ] || sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends nodejs npm >/dev/null
fi
if [ ! -f "$ground/node_modules/openmct/dist/openmct.js" ] || [ ! -d "$ground/node_modules/ws" ] ||
   [ "$ground/package-lock.json" -nt "$ground/node_modules/.package-lock.json" ]; then
  echo "tools/ground.sh: npm ci in tools/ground"
  (cd "$ground" && PUPPETEER_SKIP_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error)
fi

if [ ! -f "$dictionary" ]; then
  gen="$build/tools/dictionary/freefloat-dictionary"
  [ -x "$gen" ] || die "$dictionary is missing and $gen is not built (ninja -C $build freefloat-dictionary)"
  "$gen" --out "$dictionary"
fi

fw="$build/tools/freefloat/freefloat-fw"
if [ -n "$run_scenario" ]; then
  [ -f "$run_scenario" ] || die "--run $run_scenario: no such scenario file"
  [ -x "$fw" ] || die "$fw is not built (ninja -C $build freefloat-fw)"
fi

# The bridge first: its ready line gives the UDP port the run sends to.
log=$(mktemp -t freefloat-ground.XXXXXX)
node "$ground/bridge.js" --dictionary "$dictionary" "${bridge_args[@]}" > >(tee "$log") 2>&1 &
bridge=$!
fw_pid=""
cleanup() {
  [ -z "$fw_pid" ] || kill "$fw_pid" 2>/dev/null || true
  kill "$bridge" 2>/dev/null || true
  wait 2>/dev/null || true
  rm -f "$log"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
for _ in $(seq 100); do
  grep -q 'freefloat-ground: ready' "$log" 2>/dev/null && break
  kill -0 "$bridge" 2>/dev/null || die "the bridge did not start (see above)"
  sleep 0.1
done
grep -q 'freefloat-ground: ready' "$log" || die "the bridge did not say it was ready within 10 s"
udp=$(sed -n 's/.*telemetry on udp \([^,)]*\).*/\1/p' "$log" | head -1)
url=$(sed -n 's/.*ready: \(http[^ ]*\).*/\1/p' "$log" | head -1)
echo "tools/ground.sh: the ground display is at $url"

if [ -n "$run_scenario" ]; then
  fw_args=("$run_scenario" --bus direct --realtime --ground "$udp")
  [ -z "$inject" ] || fw_args+=(--inject-invalid-at "$inject")
  [ -z "$duration" ] || fw_args+=(--duration "$duration")
  [ -z "$rate" ] || fw_args+=(--telemetry-rate "$rate")
  # The plant on the loop's thread unless asked otherwise: a plant thread of SCHED_OTHER beside a
  # browser on a small machine falls behind, and the stale measurements end the run in safe hold.
  case " ${fw_extra[*]} " in *" --plant "*) ;; *) fw_args+=(--plant inline) ;; esac
  # Without the privilege for SCHED_FIFO the loop runs as SCHED_OTHER.
  [ "$(id -u)" = 0 ] || fw_args+=(--priority 0)
  fw_args+=("${fw_extra[@]}")
  echo "tools/ground.sh: $fw ${fw_args[*]}"
  "$fw" "${fw_args[@]}" &
  fw_pid=$!
  wait "$fw_pid" || echo "tools/ground.sh: freefloat-fw exited with $?"
  fw_pid=""
  echo "tools/ground.sh: the run ended; the bridge goes on (Ctrl-C to stop it)"
fi
wait "$bridge"

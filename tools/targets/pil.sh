#!/usr/bin/env bash
# Processor in the loop: the controller image (freefloat-fw.elf, the emulated Cortex-M7 of
# qemu-system-arm -M mps2-an500) closed in a loop with the host simulator (freefloat-sim) over the
# image's UART, speaking slcan, in lockstep (the image's SYNC is the simulator's clock).
#
#   tools/targets/pil.sh --mode torque|velocity --out DIR [--duration S]
#
# 1. builds what is missing: the cortex-m7 preset's freefloat-fw (build/cortex-m7), and freefloat
#    and freefloat-sim in the host build (FF_HOST_BUILD, default build/host; configured if absent);
# 2. writes the stored configuration (freefloat config SCENARIO --mode M --out DIR/config.bin);
# 3. runs the host's reference: freefloat run SCENARIO --mode M --bus virtual --out DIR/host-virtual;
# 4. runs the loop: qemu (-icount shift=0, semihosting: the configuration and the duration; UART0 on
#    a Unix socket, qemu the server, waiting for the simulator before the image starts) and
#    freefloat-sim SCENARIO --mode M --bus slcan:SOCKET --out DIR --candump DIR/candump.log; the
#    image's report goes to DIR/fw.txt, the simulator's to DIR/sim.txt;
# 5. compares: DIR/summary.json's max_position_error_m and position_error_at_end_m with the
#    reference's (each within FF_PIL_TOLERANCE_M, default 1e-6 m), and DIR/candump.log with the
#    reference's (tools/targets/compare_candump.py; reported, not a condition), and writes
#    DIR/pil.json (the image's figures, the wall time, the comparison).
# Exit status 0 only if both processes succeeded and the run reached the reference's results.
#
# The scenario is sim/scenarios/paper.yaml (FF_PIL_SCENARIO to change it); --duration other than the
# scenario's runs a copy of it with that duration (in DIR), for the reference run too.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
mode="" out="" duration=""
while (($#)); do
  case $1 in
  --mode) mode=$2; shift 2 ;;
  --out) out=$2; shift 2 ;;
  --duration) duration=$2; shift 2 ;;
  -h | --help) sed -n '2,25p' "$0"; exit 0 ;;
  *) echo "pil.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
[[ $mode == torque || $mode == velocity ]] || { echo "pil.sh: --mode torque|velocity is required" >&2; exit 2; }
[[ -n $out ]] || { echo "pil.sh: --out DIR is required" >&2; exit 2; }
mkdir -p "$out"
out=$(cd "$out" && pwd)
host_build=${FF_HOST_BUILD:-$root/build/host}
m7_build=$root/build/cortex-m7
scenario=${FF_PIL_SCENARIO:-$root/sim/scenarios/paper.yaml}
tolerance=${FF_PIL_TOLERANCE_M:-1e-6}
qemu=${FF_QEMU:-qemu-system-arm}
wall_limit=${FF_PIL_WALL_LIMIT_S:-1800}

# ---- 1. build (FF_PIL_NO_BUILD=1: take the binaries as they are) ----
if [[ ${FF_PIL_NO_BUILD:-0} != 1 ]]; then
  if [[ ! -f $m7_build/build.ninja ]]; then
    (cd "$root" && cmake --preset cortex-m7 >/dev/null)
  fi
  cmake --build "$m7_build" --target freefloat-fw >/dev/null
  if [[ ! -f $host_build/build.ninja ]]; then
    cmake -S "$root" -B "$host_build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
  fi
  cmake --build "$host_build" --target freefloat freefloat-sim >/dev/null
fi
elf=$m7_build/tools/targets/images/freefloat-fw.elf
freefloat=$host_build/tools/freefloat/freefloat
sim=$host_build/tools/freefloat/freefloat-sim

# A scenario of another duration: a copy beside the outputs, its robot path made absolute.
scenario_duration=$(sed -n 's/^duration:[[:space:]]*\([0-9.]*\).*/\1/p' "$scenario" | head -1)
if [[ -n $duration && $duration != "$scenario_duration" ]]; then
  sdir=$(cd "$(dirname "$scenario")" && pwd)
  sed -e "s|^robot:[[:space:]]*\([^/][^[:space:]]*\)|robot: $sdir/\1|" -e "s|^duration:.*|duration: $duration|" \
    "$scenario" >"$out/scenario.yaml"
  scenario=$out/scenario.yaml
fi
duration=${duration:-$scenario_duration}

# ---- 2. stored configuration ----
"$freefloat" config "$scenario" --mode "$mode" --out "$out/config.bin" >"$out/config.txt"

# ---- 3. the host reference on the virtual bus ----
t0=$(date +%s.%N)
"$freefloat" run "$scenario" --mode "$mode" --bus virtual --out "$out/host-virtual" --force >"$out/host-virtual.txt" 2>&1 ||
  { cat "$out/host-virtual.txt"; echo "pil.sh: the host virtual-bus run failed" >&2; exit 1; }
t1=$(date +%s.%N)

# ---- 4. the loop ----
sockdir=$(mktemp -d /tmp/ff-pil.XXXXXX)
sock=$sockdir/uart.sock
qemu_pid="" sim_pid=""
cleanup() {
  [[ -n $sim_pid ]] && kill "$sim_pid" 2>/dev/null || true
  [[ -n $qemu_pid ]] && kill "$qemu_pid" 2>/dev/null || true
  rm -rf "$sockdir"
}
trap cleanup EXIT
rm -f "$out/candump.log" "$out/summary.json" "$out/log.csv"
t2=$(date +%s.%N)
# qemu is the socket's server and starts the image only once the simulator has connected
# (wait=on), so not a byte of the start-up is lost. -icount shift=0: 1 ns of emulated time per
# instruction, what the image's CMSDK timer counts.
timeout "$wall_limit" "$qemu" -M mps2-an500 -nographic -monitor none -icount shift=0 \
  -semihosting-config "enable=on,target=native,arg=freefloat-fw,arg=$out/config.bin,arg=$duration" \
  -chardev "socket,id=can,path=$sock,server=on,wait=on" -serial chardev:can \
  -kernel "$elf" >"$out/fw.txt" 2>&1 &
qemu_pid=$!
for _ in $(seq 1 200); do
  [[ -S $sock ]] && break
  kill -0 "$qemu_pid" 2>/dev/null || break
  sleep 0.05
done
[[ -S $sock ]] || { cat "$out/fw.txt"; echo "pil.sh: qemu did not create $sock" >&2; exit 1; }
timeout "$wall_limit" "$sim" "$scenario" --mode "$mode" --bus "slcan:$sock" --out "$out" --force \
  --candump "$out/candump.log" >"$out/sim.txt" 2>&1 &
sim_pid=$!
fw_status=0 sim_status=0
wait "$sim_pid" || sim_status=$?
sim_pid=""
# The image ends moments after the simulator (it exits right after its NMT stop, which ends the
# simulator's run; a simulator that failed leaves it without frames, which it reports after its
# link timeout): a grace period bounds an image that does neither.
for _ in $(seq 1 600); do
  kill -0 "$qemu_pid" 2>/dev/null || break
  sleep 0.1
done
kill "$qemu_pid" 2>/dev/null || true
wait "$qemu_pid" || fw_status=$?
qemu_pid=""
t3=$(date +%s.%N)
cat "$out/fw.txt"
echo "---- freefloat-sim"
cat "$out/sim.txt"

# ---- 5. results ----
status=0
((fw_status == 0)) || { echo "pil.sh: the image failed (qemu exit status $fw_status)"; status=1; }
((sim_status == 0)) || { echo "pil.sh: freefloat-sim failed (exit status $sim_status)"; status=1; }
candump_status=0
if [[ -f $out/candump.log && -f $out/host-virtual/candump.log ]]; then
  python3 "$root/tools/targets/compare_candump.py" "$out/candump.log" "$out/host-virtual/candump.log" \
    --label-a PIL --label-b virtual --json "$out/candump_compare.json" || candump_status=$?
else
  echo "pil.sh: no candump to compare"
  candump_status=2
fi
python3 - "$out" "$mode" "$tolerance" "$t0" "$t1" "$t2" "$t3" "$fw_status" "$sim_status" "$candump_status" <<'EOF' || status=1
import json, os, re, sys
out, mode, tol = sys.argv[1], sys.argv[2], float(sys.argv[3])
t0, t1, t2, t3 = (float(v) for v in sys.argv[4:8])
fw_status, sim_status, candump_status = (int(v) for v in sys.argv[8:11])
fw = open(os.path.join(out, "fw.txt")).read()
timing = {}
for m in re.finditer(r"timing: (\w+ \w+)\s+n=(\d+)\s+instructions min (\d+) mean (\d+) max (\d+)", fw):
    timing[m.group(1)] = {"n": int(m.group(2)), "min": int(m.group(3)), "mean": int(m.group(4)), "max": int(m.group(5))}
def grab(pattern, cast=int):
    m = re.search(pattern, fw)
    return cast(m.group(1)) if m else None
report = {
    "mode": mode,
    "frames": grab(r"freefloat-fw: (\d+) frames \("),
    "startup_ms": grab(r"start-up (\d+) ms \("),
    "stack_high_water_bytes": grab(r"stack: high-water mark (\d+) bytes"),
    "link_errors": grab(r"link: errors (\d+) "),
    "instructions": timing,
    "wall_time_s": {"host_virtual_run": round(t1 - t0, 2), "pil_run": round(t3 - t2, 2)},
    "fw_status": fw_status, "sim_status": sim_status,
    "candump_equal": candump_status == 0,
}
ok = fw_status == 0 and sim_status == 0
try:
    pil = json.load(open(os.path.join(out, "summary.json")))
    ref = json.load(open(os.path.join(out, "host-virtual", "summary.json")))
except (OSError, ValueError) as e:
    print(f"pil.sh: no summary to compare: {e}")
    pil, ref, ok = {}, {}, False
print(f"\n| PIL ({mode} input) | emulated M7 over slcan | host, virtual bus | difference |")
print("|---|---:|---:|---:|")
cmp = {}
for key in ("max_position_error_m", "position_error_at_end_m"):
    a, b = pil.get(key), ref.get(key)
    if a is None or b is None:
        print(f"| {key} | {a} | {b} | missing |")
        ok = False
        continue
    d = abs(a - b)
    cmp[key] = {"pil": a, "host_virtual": b, "difference": d}
    print(f"| {key} | {a:.9g} | {b:.9g} | {d:.3g} |")
    if d > tol:
        ok = False
report["results"] = cmp
report["tolerance_m"] = tol
report["reached_reference"] = ok
print(f"wall time: PIL run {t3 - t2:.1f} s (host virtual-bus run {t1 - t0:.1f} s)")
for key, name in (("cycle outer", "outer frame (receive + compute)"), ("cycle inner", "inner frame (receive + compute)"),
                  ("step outer", "  compute, outer"), ("step inner", "  compute, inner")):
    if key in timing:
        t = timing[key]
        print(f"instructions per {name}: min {t['min']} mean {t['mean']} max {t['max']} (n = {t['n']})")
json.dump(report, open(os.path.join(out, "pil.json"), "w"), indent=1)
print(f"pil.sh: {mode}: " + ("PASS: the PIL run reached the reference's results" if ok else "FAIL"))
sys.exit(0 if ok else 1)
EOF
exit $status

#!/usr/bin/env bash
# CI for the flight-like targets: installs the toolchains (Debian packages), then
#   cortex-m7: builds the bare-metal images (tools/targets/images: freefloat-replay.elf,
#              freefloat-fw.elf, freefloat-fw-n7.elf), checks each for heap/exception/unwinder
#              symbols, the size budgets (flash <= 256 KiB, static RAM <= 64 KiB) and the
#              worst-case stack; records the paper scenario over the virtual CAN bus on the host in
#              both modes, cuts each candump log into the replay image's input, and replays both
#              under qemu-system-arm -M mps2-an500 (-semihosting, -icount shift=0): every frame the
#              firmware sends must equal the recorded run's, bit for bit; then the processor in the
#              loop in both modes (tools/targets/pil.sh: freefloat-fw.elf on qemu, closed with
#              freefloat-sim over the UART in slcan): each must reach the host virtual-bus run's
#              results;
#   aarch64, s390x (big-endian): cross-builds the firmware and codec unit tests and runs them
#              under qemu-user-static.
# Prints how long each stage took. Environment: FF_HOST_BUILD (default build/host: its freefloat
# records the runs, and its ff-replay-input if the host build includes tools/targets), FF_TARGETS
# (default "cortex-m7 aarch64 s390x"), FF_TARGETS_OUT (default build/targets-out).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root"
host_build=${FF_HOST_BUILD:-$root/build/host}
out=${FF_TARGETS_OUT:-$root/build/targets-out}
targets=${FF_TARGETS:-cortex-m7 aarch64 s390x}
scenario=$root/sim/scenarios/paper.yaml
mkdir -p "$out"

declare -a stage_names=() stage_secs=()
stage_start=0
stage_name=""
stage() {
  local now
  now=$(date +%s)
  if [[ -n $stage_name ]]; then
    stage_names+=("$stage_name")
    stage_secs+=($((now - stage_start)))
  fi
  stage_name=${1:-}
  stage_start=$now
  [[ -n $stage_name ]] && echo "==== targets: $stage_name"
  return 0
}
summary() {
  echo "==== targets: time per stage"
  local i total=0
  for i in "${!stage_names[@]}"; do
    printf '  %-34s %4d s\n' "${stage_names[$i]}" "${stage_secs[$i]}"
    total=$((total + stage_secs[i]))
  done
  printf '  %-34s %4d s\n' total "$total"
}

stage "install"
pkgs=(gcc-arm-none-eabi binutils-arm-none-eabi picolibc-arm-none-eabi libstdc++-arm-none-eabi-picolibc
      g++-aarch64-linux-gnu g++-s390x-linux-gnu qemu-user-static qemu-system-arm googletest libeigen3-dev
      cmake ninja-build python3 libcli11-dev nlohmann-json3-dev)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "installing: ${missing[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

status=0
fail() { echo "targets: FAILED: $*"; status=1; }

for target in $targets; do
  case $target in
  cortex-m7)
    stage "cortex-m7: build"
    cmake --preset cortex-m7 >/dev/null
    cmake --build --preset cortex-m7
    images=$root/build/cortex-m7/tools/targets/images
    elf=$images/freefloat-replay.elf

    stage "cortex-m7: heap, size, stack"
    for image in freefloat-replay:3 freefloat-fw:3 freefloat-fw-n7:7 freefloat-frame-bench:7; do
      name=${image%%:*} n=${image##*:}
      python3 tools/targets/check_heap.py "$images/$name.elf" || fail "heap check ($name)"
      python3 tools/targets/stack_usage.py "$root/build/cortex-m7" "$images/$name.elf" --joints "$n" --budget 16384 \
        --json "$out/stack-$name.json" || fail "stack usage ($name)"
      python3 tools/targets/size_report.py "$images/$name.elf" --joints "$n" --stack-json "$out/stack-$name.json" \
        --json "$out/size-$name.json" | tee "$out/size-$name.md" || fail "size budgets ($name)"
    done

    stage "cortex-m7: record + cut (host)"
    # The host tools: freefloat records the runs; ff-replay-input comes from the host build when
    # tools/CMakeLists.txt adds tools/targets, else from a build of its own (build/targets-host).
    tool_build=$host_build
    if ! cmake --build "$host_build" --target ff-replay-input freefloat >/dev/null 2>&1; then
      tool_build=$root/build/targets-host
      echo "host build has no ff-replay-input: building it in $tool_build"
      cmake -S tools/targets/host -B "$tool_build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
      cmake --build "$tool_build" --target ff-replay-input freefloat
    fi
    freefloat=$(find "$tool_build" -path '*tools/freefloat/freefloat' -type f | head -1)
    make_input=$(find "$tool_build" -name ff-replay-input -type f | head -1)
    for mode in torque velocity; do
      "$freefloat" run "$scenario" --mode "$mode" --bus virtual --out "$out/run-$mode" --force >"$out/run-$mode.txt" 2>&1 ||
        { cat "$out/run-$mode.txt"; fail "host run ($mode)"; continue; }
      "$make_input" --scenario "$scenario" --mode "$mode" --candump "$out/run-$mode/candump.log" \
        --out "$out/replay-$mode.bin" || fail "replay input ($mode)"
    done

    stage "cortex-m7: replay (qemu)"
    for mode in torque velocity; do
      python3 tools/targets/run_replay.py "$elf" "$out/replay-$mode.bin" --label "$mode" \
        --json "$out/replay-$mode.json" | tee "$out/replay-$mode.txt" || fail "replay ($mode)"
    done

    # The N = 7 outer frame with each null-space term, in both input modes, from arm7_singular's
    # stored configurations (docs/benchmarks.md section 9).
    stage "cortex-m7: frame bench, N = 7 (qemu)"
    python3 tools/targets/frame_bench.py "$images/freefloat-frame-bench.elf" --scenario sim/scenarios/arm7_singular.yaml \
      --freefloat "$freefloat" --out-dir "$out" --json "$out/frame-bench.json" | tee "$out/frame-bench.txt" ||
      fail "frame bench"

    # The PIL runs are shortened in CI (FF_PIL_DURATION s of the 15 s paper run, default 4: the
    # qemu UART hands the image one character per main-loop pass, and the full runs take 4-5 min
    # each); the full runs are `tools/targets/pil.sh --mode M --out DIR`.
    stage "cortex-m7: PIL (qemu + freefloat-sim)"
    for mode in torque velocity; do
      if FF_HOST_BUILD=$host_build bash tools/targets/pil.sh --mode "$mode" --duration "${FF_PIL_DURATION:-4}" \
        --out "$out/pil-$mode" >"$out/pil-$mode.txt" 2>&1; then
        sed -n '/^| PIL/,$p' "$out/pil-$mode.txt"
      else
        grep -v '^(' "$out/pil-$mode.txt" | tail -40
        fail "processor in the loop ($mode)"
      fi
    done
    ;;
  aarch64 | s390x)
    stage "$target: build + tests (qemu-user)"
    bash tools/targets/cross_tests.sh "$target" || fail "$target tests"
    if [[ $target == aarch64 ]]; then
      # The aarch64 freefloat-fw (from a stored configuration, statically linked) under
      # qemu-aarch64-static inside user-mode Linux, against the x86 freefloat-sim over vcan0, in
      # lockstep: its log must equal the first FF_A64_DURATION s (default 3) of the host's
      # virtual-bus run of the paper scenario, byte for byte.
      stage "aarch64: in the loop over vcan0"
      a64_fw=$root/build/aarch64/tools/freefloat/freefloat-fw
      sim_exe=$(find "$host_build" -path '*tools/freefloat/freefloat-sim' -type f | head -1)
      ff_exe=$(find "$host_build" -path '*tools/freefloat/freefloat' -type f | head -1)
      for mode in torque velocity; do
        "$ff_exe" config "$scenario" --mode "$mode" --out "$out/a64-$mode.cfg" >/dev/null || { fail "config ($mode)"; continue; }
        [[ -f $out/run-$mode/log.csv ]] || "$ff_exe" run "$scenario" --mode "$mode" --bus virtual --out "$out/run-$mode" >/dev/null
        if bash tools/targets/aarch64_loop.sh --fw "$a64_fw" --sim "$sim_exe" --scenario "$scenario" --mode "$mode" \
          --config "$out/a64-$mode.cfg" --duration "${FF_A64_DURATION:-3}" --out "$out/a64-$mode" >"$out/a64-$mode.txt" 2>&1; then
          rows=$(wc -l <"$out/a64-$mode/log.csv")
          if head -n "$rows" "$out/run-$mode/log.csv" | cmp -s - "$out/a64-$mode/log.csv"; then
            echo "aarch64 ($mode): log.csv ($rows rows) equal to the x86 virtual-bus run's, byte for byte"
          else
            fail "aarch64 ($mode): log.csv differs from the x86 run's: $(head -n "$rows" "$out/run-$mode/log.csv" | cmp - "$out/a64-$mode/log.csv")"
          fi
        else
          tail -30 "$out/a64-$mode.txt"
          fail "aarch64 in the loop ($mode)"
        fi
      done
    fi
    ;;
  *)
    fail "unknown target $target"
    ;;
  esac
done
stage
summary
exit $status

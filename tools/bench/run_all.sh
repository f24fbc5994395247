#!/usr/bin/env bash
# Runs every benchmark of the project and writes docs/benchmarks.md:
#   microbench  freefloat-microbench: the model's pieces, whole outer and inner frames, the CANopen
#               cycle (N = 3 and 7) and Orocos KDL side by side (N = 7), median of REPETITIONS runs;
#   callgrind   instructions per call of each piece, per step over the whole paper run (both inputs:
#               freefloat-steps record + replay under callgrind), and where a whole run spends them;
#   simspeed    real-time factor of the paper scenario in one process, direct port and virtual CAN
#               bus, both inputs, best of 3 (freefloat run); over vcan0 (lockstep, two processes)
#               natively if this kernel has CAN, else inside user-mode Linux (paper_vcan_tests);
#   summaryrun  the paper run summary-only (in one process, no file) beside the full-log run, virtual
#               bus, both inputs, 9 alternating repetitions (summary_run_bench.sh; printed, not in the report);
#   jitter      freefloat-jitter --duration JITTER_S beside cyclictest, if that program is built, and
#               again with --plant inline (the simulator on the real-time thread) unless JITTER_INLINE=0;
#   ground      the ground link's cost on the loop (ground_link_bench.py: runs without and with
#               --ground side by side, GROUND_PAIRS pairs of GROUND_S s);
#   report      docs/benchmarks.md from all of the above (tools/bench/report.py, pil_section.py,
#               ground_link_bench.py --insert).
# A user command, not CI: it takes about 4-6 minutes with JITTER_S=30. Prints how long each stage took.
#
# Environment: FF_BUILD (default build/host), FF_BENCH_OUT (default out/bench), JITTER_S (30), JITTER_INLINE (1),
# REPETITIONS (10), MIN_TIME (0.05 s per repetition), FF_BENCH_DOC (default docs/benchmarks.md).
source "$(dirname "$0")/../ci/common.sh"
FF_PACKAGES+=(libbenchmark-dev liborocos-kdl-dev valgrind rt-tests python3)
out=${FF_BENCH_OUT:-$FF_ROOT/out/bench}
doc=${FF_BENCH_DOC:-$FF_ROOT/docs/benchmarks.md}
jitter_s=${JITTER_S:-30}
reps=${REPETITIONS:-10}
min_time=${MIN_TIME:-0.05}
here=$FF_ROOT/tools/bench
rm -rf "$out"
mkdir -p "$out/callgrind" "$out/sim"
stages=$out/stages.tsv
: >"$stages"

stage_name=""
stage_start=0
stage() {  # like ff_stage, and keeps each stage's time for the report
  local now
  now=$(date +%s%N)
  [ -z "$stage_name" ] || printf '%s\t%d\n' "$stage_name" $(( (now - stage_start) / 1000000 )) >>"$stages"
  stage_name=${1:-}
  stage_start=$now
  ff_stage "$@"
}

{ date -u +%Y-%m-%dT%H:%M:%SZ; cat /proc/loadavg; } >"$out/start.txt"

stage install
ff_install_missing

stage build
cmake -S "$FF_ROOT" -B "$FF_BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
targets=(freefloat freefloat-microbench freefloat-steps freefloat-summary-bench)
have_jitter_target=0
if cmake --build "$FF_BUILD" --target help | grep -q '^freefloat-jitter:'; then
  targets+=(freefloat-jitter)
  have_jitter_target=1
fi
cmake --build "$FF_BUILD" -j "$(nproc)" --target "${targets[@]}"
ff=$FF_BUILD/tools/freefloat/freefloat
mb=$FF_BUILD/tools/bench/freefloat-microbench
steps=$FF_BUILD/tools/bench/freefloat-steps
paper=$FF_ROOT/sim/scenarios/paper.yaml

stage microbench
"$mb" --benchmark_repetitions="$reps" --benchmark_report_aggregates_only=true \
  --benchmark_enable_random_interleaving=true --benchmark_min_time="$min_time" --benchmark_color=false \
  --benchmark_out="$out/microbench.json" --benchmark_out_format=json | tee "$out/microbench.txt"

stage callgrind
cg=(valgrind --tool=callgrind --dump-line=no --dump-instr=no)
# Instructions per call of each piece (1000 calls each, collection on only around them).
"${cg[@]}" --collect-atstart=no --instr-atstart=no --callgrind-out-file="$out/callgrind/pieces.out" "$mb" --callgrind=1000 \
  >"$out/callgrind/pieces.log" 2>&1
python3 "$here/callgrind_summary.py" pieces "$out/callgrind/pieces.out" "$out/callgrind/pieces.json"
# Every step of the paper run, both inputs: recorded natively with the simulator, replayed under
# callgrind without it (one dump per step).
for mode in torque velocity; do
  "$steps" record "$paper" "$mode" "$out/callgrind/$mode.rec" | tee "$out/callgrind/steps-$mode.log"
  "${cg[@]}" --collect-atstart=no --instr-atstart=no --callgrind-out-file="$out/callgrind/steps-$mode.out" \
    "$steps" replay "$paper" "$mode" "$out/callgrind/$mode.rec" 2>"$out/callgrind/steps-$mode.valgrind" \
    | tee -a "$out/callgrind/steps-$mode.log"
  python3 "$here/callgrind_summary.py" steps "$out/callgrind/steps-$mode.out" "$out/callgrind/steps-$mode.json"
  "$steps" replay "$paper" "$mode" "$out/callgrind/$mode.rec" | tee -a "$out/callgrind/steps-$mode.log"
  rm -f "$out/callgrind/$mode.rec"
done
# Where a whole run goes: the paper scenario shortened to 1 s, on both ports.
sed -e "s#^robot: .*#robot: $FF_ROOT/sim/robots/paper_planar.urdf#" -e 's#^duration: .*#duration: 1#' \
  "$paper" >"$out/callgrind/paper_1s.yaml"
for bus in direct virtual; do
  "${cg[@]}" --callgrind-out-file="$out/callgrind/run-$bus.out" \
    "$ff" run "$out/callgrind/paper_1s.yaml" --bus "$bus" --out "$out/callgrind/run-$bus" --force >/dev/null 2>&1
  python3 "$here/callgrind_summary.py" run "$out/callgrind/run-$bus.out" "$out/callgrind/run-$bus.json" \
    "run_direct<" "run_virtual_bus<"
  rm -f "$out/callgrind/run-$bus.out"
done

stage simspeed
for bus in direct virtual; do
  for mode in torque velocity; do
    for i in 1 2 3; do
      echo "$bus $mode #$i: $("$ff" run "$paper" --bus "$bus" --mode "$mode" --out "$out/sim/$bus-$mode-$i" --force \
        | grep -o 'wall [^(]*([^)]*)')"
    done
  done
done
if ip link show vcan0 >/dev/null 2>&1; then
  for i in 1 2 3; do
    echo "vcan0 torque #$i: $("$ff" run "$paper" --bus vcan0 --mode torque --out "$out/sim/vcan0-torque-$i" --force \
      | grep -o 'wall [^(]*([^)]*)')"
  done
else
  # No CAN in this kernel: the lockstep run where CI runs it, inside user-mode Linux. paper_vcan_tests
  # runs the paper scenario over vcan0 and over the virtual bus, both inputs, in the guest, and keeps
  # each run's summary.json.
  vcan_out=$FF_BUILD/vcan-output
  rm -rf "$vcan_out/paper_torque" "$vcan_out/paper_velocity"
  if cmake --build "$FF_BUILD" -j "$(nproc)" --target paper_vcan_tests >/dev/null &&
    "$FF_ROOT/tools/vcan/run_vcan_tests.sh" "$FF_BUILD" -- -R '^paper_vcan_tests$' >"$out/sim/uml.log" 2>&1; then
    for mode in torque velocity; do
      for bus in vcan virtual; do
        if [ -f "$vcan_out/paper_$mode/$bus/summary.json" ]; then
          mkdir -p "$out/sim/uml-$bus-$mode-1"
          cp "$vcan_out/paper_$mode/$bus/summary.json" "$out/sim/uml-$bus-$mode-1/"
        fi
      done
    done
    grep -h 'wall [^(]*(' "$out/sim/uml.log" || true
  else
    echo "no CAN in this kernel, and user-mode Linux did not run it (see $out/sim/uml.log)" | tee "$out/sim/vcan0.txt"
  fi
fi

# The summary-only run (a Monte Carlo campaign's, no file) beside the full-log run, virtual bus.
stage summaryrun
FF_BUILD=$FF_BUILD "$here/summary_run_bench.sh" 9 virtual | tee "$out/sim/summary-run.txt"

stage jitter
jitter=$FF_BUILD/tools/bench/freefloat-jitter
if [ "$have_jitter_target" = 1 ] && [ -x "$jitter" ]; then
  "$jitter" --duration "$jitter_s" --out "$out/jitter" || echo "freefloat-jitter exited with $?" | tee "$out/jitter.failed"
  # The same with the simulator inline on the real-time thread (the old way), for comparison.
  if [ "${JITTER_INLINE:-1}" = 1 ]; then
    "$jitter" --duration "$jitter_s" --plant inline --out "$out/jitter-inline" \
      || echo "freefloat-jitter --plant inline exited with $?" | tee "$out/jitter-inline.failed"
  fi
  if [ -f "$out/jitter/jitter.png" ]; then
    mkdir -p "$FF_ROOT/docs/figures"
    cp "$out/jitter/jitter.png" "$FF_ROOT/docs/figures/jitter.png"
  fi
else
  echo "freefloat-jitter is not built yet: no jitter benchmark" | tee "$out/jitter.missing"
fi

stage ground
# The ground link's cost on the real-time loop: runs without and with --ground, side by side.
python3 "$here/ground_link_bench.py" "$FF_BUILD/tools/freefloat/freefloat-fw" --pairs "${GROUND_PAIRS:-20}" \
  --duration "${GROUND_S:-2}" --json "$out/ground_link.json"

stage report
{ date -u +%Y-%m-%dT%H:%M:%SZ; cat /proc/loadavg; } >"$out/end.txt"
python3 "$here/report.py" --out "$out" --doc "$doc" --jitter-seconds "$jitter_s" --repetitions "$reps" \
  --min-time "$min_time"
# The image's instructions per frame, from the processor-in-the-loop runs of the targets stage
# (tools/targets/ci_targets.sh, or tools/targets/pil.sh by hand) when their outputs are there.
pil=${FF_PIL_OUT:-$FF_ROOT/build/targets-out}
if [ -f "$pil/pil-torque/pil.json" ] && [ -f "$pil/pil-velocity/pil.json" ]; then
  python3 "$here/pil_section.py" "$pil/pil-torque" "$pil/pil-velocity" --insert "$doc"
else
  echo "no processor-in-the-loop runs in $pil (run tools/targets/ci_targets.sh first): section 6 not written"
fi
python3 "$here/ground_link_bench.py" --from-json "$out/ground_link.json" --insert "$doc"
stage
echo "wrote $doc"

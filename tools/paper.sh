#!/usr/bin/env bash
# Sets up and runs the paper scenario: torque input, velocity input with the ideal drive, and
# velocity input with the PI drive, on the in-process port without a bus (the paper's experiment);
# then both inputs again through the CANopen master and the drive emulators on the in-process
# virtual CAN bus, compared with the runs without a bus; then draws the paper's figures into
# docs/figures. Runs go to out/paper/{torque,velocity,pi,can-torque,can-velocity}. Last, the
# singularity comparison (transpose law vs. the RMRC baseline) into out/singularity, and the
# null-space terms of the 7-joint arm into out/redundancy.
# Prints how long each stage took.
source "$(dirname "$0")/ci/common.sh"
ff_stage install
ff_install_missing
ff_stage build
ff_build
ff_stage run
out=${FF_OUT:-$FF_ROOT/out/paper}
ff="$FF_BUILD/tools/freefloat/freefloat"
scenario="$FF_ROOT/sim/scenarios/paper.yaml"
"$ff" run "$scenario" --bus direct --mode torque --out "$out/torque" --force
"$ff" run "$scenario" --bus direct --mode velocity --drive ideal --out "$out/velocity" --force
"$ff" run "$scenario" --bus direct --mode velocity --drive pi --out "$out/pi" --force
ff_stage can
"$ff" run "$scenario" --bus virtual --mode torque --out "$out/can-torque" --force
"$ff" run "$scenario" --bus virtual --mode velocity --drive ideal --out "$out/can-velocity" --force
for m in torque velocity; do
  echo "CAN ($m input) against the run without a bus:"
  /usr/bin/python3 "$FF_ROOT/tools/plot/compare_runs.py" "$out/$m" "$out/can-$m"
done
"$ff" busload
ff_stage figures
/usr/bin/python3 "$FF_ROOT/tools/plot/results_table.py" "$out/torque" "$out/velocity" "$out/pi"
/usr/bin/python3 "$FF_ROOT/tools/plot/paper_figures.py" --torque "$out/torque" --velocity "$out/velocity" \
  --pi "$out/pi" --out "${FF_FIGURES:-$FF_ROOT/docs/figures}"
# The singularity claim: the transpose law beside the RMRC baseline on a path through the
# stretched-out arm, planar and 7-joint; writes out/singularity{,-arm7} and
# docs/figures/singularity{,_arm7}.png.
ff_stage singularity
sing_out=${FF_OUT_SINGULARITY:-$FF_ROOT/out/singularity}
"$FF_BUILD/tools/studies/freefloat-singularity" "$FF_ROOT/sim/scenarios/singular.yaml" --out "$sing_out"
/usr/bin/python3 "$FF_ROOT/tools/plot/singularity.py" "$sing_out" --out "${FF_FIGURES:-$FF_ROOT/docs/figures}/singularity.png"
"$FF_BUILD/tools/studies/freefloat-singularity" "$FF_ROOT/sim/scenarios/arm7_singular.yaml" --out "$sing_out-arm7"
/usr/bin/python3 "$FF_ROOT/tools/plot/singularity.py" "$sing_out-arm7" --out "${FF_FIGURES:-$FF_ROOT/docs/figures}/singularity_arm7.png"
# The null-space terms of the 7-joint arm, with and without each: out/redundancy and
# docs/figures/redundancy_{base,rates,tracking}.png.
ff_stage redundancy
/usr/bin/python3 "$FF_ROOT/tools/studies/redundancy.py" "$FF_BUILD" --out "${FF_OUT_REDUNDANCY:-$FF_ROOT/out/redundancy}" \
  --figures "${FF_FIGURES:-$FF_ROOT/docs/figures}"
ff_stage

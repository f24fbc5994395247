# The fault campaign: every fault kind of the fault matrix (tests/integration/fault_matrix_test.cpp,
# README "The fault matrix") injected at a random time while the paper robot moves, in both input
# modes, on the virtual bus. Each run must detect its fault within the kind's stated bound (from
# the fault's start) and reach the kind's reaction: disabled (safe hold, then the drives off) for
# the faults that stop the arm, degraded for the CAN controller's error-warning and error-passive,
# nominal for reordered frames (harmless), without a joint past its velocity limit on the way. Any
# miss is listed in report.md with its run's index.
#   freefloat campaign plan sim/campaigns/paper_faults.yaml --runs 2000 --seed 1 --out out/campaigns/faults
#   freefloat campaign run out/campaigns/faults --jobs 2
#   freefloat campaign report out/campaigns/faults
name: paper_faults
scenario: ../scenarios/paper.yaml
modes: [torque, velocity]
drive: ideal
bus: virtual
duration: 12            # the latest fault starts at 9 s; the slowest reaction (bus-off) takes 1 s
parameters:
  fault.kind: {dist: choice}
  fault.at: {dist: uniform, min: 0.5, max: 9.0}
fault_kinds:
  - {name: drop_burst, fault: {type: drop_frames, node: joint2, burst: 6}, detect: tpdo_missing, within_ms: 1, final_mode: disabled}
  - {name: drop_rate, fault: {type: drop_frames, node: joint1, rate: 0.6, duration: 0.5}, detect: tpdo_missing, within_ms: 20, final_mode: disabled}
  - {name: delay, fault: {type: delay_frames, node: joint3, delay_cycles: 3}, detect: tpdo_missing, within_ms: 1, final_mode: disabled}
  - {name: reorder, fault: {type: reorder_frames, node: joint2}, final_mode: nominal}
  - {name: corrupt, fault: {type: corrupt_payload, node: joint1, rate: 1.0, mask: 0x40}, detect: "velocity_limit|left_operation|encoder_mismatch", within_ms: 12, final_mode: disabled}
  # Detected once the joint has moved 1 mrad while its position does not show it: no fixed bound.
  - {name: stuck_encoder, fault: {type: stuck_encoder, node: joint1}, detect: encoder_mismatch, final_mode: disabled}
  - {name: drive_fault, fault: {type: drive_fault, node: joint2}, detect: emcy, within_ms: 1, final_mode: disabled}
  - {name: leave_operation, fault: {type: leave_operation, node: joint3}, detect: left_operation, within_ms: 1, final_mode: disabled}
  - {name: node_death, fault: {type: node_death, node: joint1}, detect: tpdo_missing, within_ms: 1, final_mode: disabled}
  - {name: babbling_node, fault: {type: babbling_node, node: joint3, frames_per_cycle: 12}, detect: tpdo_missing, within_ms: 2, final_mode: disabled}
  - {name: nav_dropout, fault: {type: nav_dropout, node: navigation}, detect: navigation_stale, within_ms: 36, final_mode: disabled}
  # The next sample is up to 10 ms after the fault's start, its flags travel in its frame 3 (3 ms
  # after the sample), and the frame that reads them is the next: 14 ms.
  - {name: nav_nan, fault: {type: nav_nan, node: navigation}, detect: invalid_measurement, within_ms: 14, final_mode: disabled}
  - {name: bus_error_warning, fault: {type: bus_error_warning, node: firmware}, detect: bus_error_warning, within_ms: 1, final_mode: degraded}
  - {name: bus_error_passive, fault: {type: bus_error_passive, node: firmware}, detect: bus_error_passive, within_ms: 1, final_mode: degraded}
  - {name: bus_off, fault: {type: bus_off, node: firmware}, detect: bus_off, within_ms: 1, final_mode: disabled}
  - {name: tx_timeout, fault: {type: tx_timeout, node: firmware}, detect: tx_timeout, within_ms: 1, final_mode: disabled}
requirements:
  torque_within_limits: true           # torque input (the ideal velocity drive's torque is not limited)
  velocity_within_limits: true         # no fault may drive a joint past its velocity limit

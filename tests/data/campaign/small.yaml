# A small campaign for the tests: 3 s of the paper run, both modes, a dispersed plant, sensor
# noise, bus jitter and one of two faults per run.
name: small
scenario: ../../../sim/scenarios/paper.yaml
modes: [torque, velocity]
drive: ideal
duration: 3
sampling: latin_hypercube
parameters:
  link.object.mass_factor: {dist: normal, mean: 1.0, sd: 0.1, min: 0.8, max: 1.2}
  link.object.com_x: {dist: uniform, min: -0.1, max: 0.1}
  drive.joint*.friction_viscous: {dist: uniform, min: 0, max: 20}
  initial.q2_deg: {dist: uniform, min: -1, max: 1}
  nav.position_noise: {dist: uniform, min: 0, max: 1.0e-4}
  nav.attitude_bias_z: {dist: uniform, min: -1.0e-4, max: 1.0e-4}
  bus.jitter_us: {dist: uniform, min: 0, max: 20}
  fault.kind: {dist: choice}
  fault.at: {dist: uniform, min: 1.0, max: 2.0}
fault_kinds:
  - {name: drive_fault, fault: {type: drive_fault, node: joint2}, detect: emcy, within_ms: 1, final_mode: disabled}
  - {name: reorder, fault: {type: reorder_frames, node: joint2}, final_mode: nominal}
requirements:
  max_position_error_m: 0.03
  torque_within_limits: true
  final_mode: nominal

# The paper robot commanded by an on-board computer (tests/vcan/onboard_computer.py): the
# controller is a CANopen node of its own (node 40) on the platform bus, where the on-board
# computer is, and the drives are on the arm bus (sim/buses/paper_obc.yaml). There is no
# path and no timeline, so the arm holds its start pose until the bus commands it. One frame of
# joint 1 is lost at 4 s (the controller's tpdo_missing: degraded, for the on-board computer to
# acknowledge). Robot, start, gains, rates and drives are paper.yaml's.
name: paper_obc
robot: ../robots/paper_planar.urdf
end_effector: poi

initial:
  base_position: [0, 0, 0]
  base_attitude_wxyz: [1, 0, 0, 0]
  q_deg: [45, -90, 45]
  dq: [0, 0, 0]

commands: []                         # no path, no timeline: every command comes from the bus

gains:
  kp: 50000
  ko: 50000
  k_lv: [5000, 5000, 5000]
  k_av: [5000, 5000, 5000]
  alpha_l: 0.8
  alpha_a: 0.8
  beta_l: 0.3
  beta_a: 0.3

rates:
  outer_period: 0.01
  inner_period: 0.001
  physics_dt: 5.0e-4

mode: torque

drives:
  velocity_drive: ideal
  torque_limit: [1.0e5, 1.0e5, 1.0e5]
  pi_kp: [1.441e6, 1.204e6, 4.20e5]
  pi_ki: [7.205e7, 6.02e7, 2.10e7]

bus: ../buses/paper_obc.yaml

faults:
  - {type: drop_frames, node: joint1, at: 4.0005, burst: 1}

duration: 9

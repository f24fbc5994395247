# The paper robot flown by a command timeline instead of one path: the paper's displacement
# (-1.5, +1.5, 0) m in two gotos queued at once (one relative, one to an absolute target), two
# gotos the controller must refuse (out of the workspace; over the 2 rad/s drive limit), then
# hold, stop (safe hold, then disabled) and recover. Everything else is paper.yaml's.
name: paper_commands
robot: ../robots/paper_planar.urdf
end_effector: poi

initial:
  base_position: [0, 0, 0]
  base_attitude_wxyz: [1, 0, 0, 0]
  q_deg: [45, -90, 45]
  dq: [0, 0, 0]

commands:
  - {at: 0.0, command: goto, frame: relative, position: [-0.75, 0.75, 0], duration: 5}
  - {at: 0.0, command: goto, position: [6.285533906, 1.5, 0], duration: 5}   # Sigma_I target
  - {at: 0.5, command: goto, position: [20, 0, 0], duration: 5}               # refused: out of reach
  - {at: 1.0, command: goto, frame: relative, position: [-1, 1, 0], duration: 0.05}  # refused: too fast
  - {at: 11.0, command: hold}
  - {at: 12.0, command: stop}
  - {at: 13.5, command: recover}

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

duration: 15

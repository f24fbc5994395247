# A wide 7-joint path: the tool frame moves 0.52 m, (-0.35, 0.3, -0.25) m, through a large part of
# the arm's workspace and turns by 30 deg about a skew axis over 8 s, with the gains of arm7_reach.
name: arm7_wide
robot: ../robots/arm7_satellite.urdf
end_effector: tool
# Seven joints at 1 kHz need more than one classic 1 Mbit/s bus: three, as sim/buses/arm7_fd.yaml
# is the one-bus CAN FD alternative (`freefloat run ... --bus-file sim/buses/arm7_fd.yaml`).
bus: ../buses/arm7_three_classic.yaml

initial:
  base_position: [0, 0, 0]
  base_attitude_wxyz: [1, 0, 0, 0]
  q_deg: [10, 40, -15, -70, 20, 60, -30]   # away from singular configurations
  dq: [0, 0, 0, 0, 0, 0, 0]

path:
  displacement: [-0.35, 0.3, -0.25]  # m, Sigma_I: 0.52 m across the workspace
  duration: 8
  orientation: slerp
  rotation_axis: [0.3, 0.5, 0.8]     # Sigma_I, normalised on load
  rotation_angle_deg: 30

gains:
  kp: 2000
  ko: 40
  k_lv: [800, 800, 800]
  k_av: [15, 15, 15]
  alpha_l: 0.8
  alpha_a: 0.8
  beta_l: 0.3
  beta_a: 0.3

rates:
  outer_period: 0.01
  inner_period: 0.001
  physics_dt: 1.0e-4

mode: torque

drives:
  velocity_drive: ideal
  # torque_limit omitted: the URDF effort limits (320, 320, 176, 176, 110, 40, 40 N m)
  # PI gains: rough guesses, kp ~ 200 rad/s x the joint's inertia, ki = 100 kp.
  pi_kp: [8000, 8000, 1000, 3000, 200, 200, 20]
  pi_ki: [8.0e5, 8.0e5, 1.0e5, 3.0e5, 2.0e4, 2.0e4, 2000]

duration: 11

# The singularity scenario with the 7-joint arm: from arm7_reach's q0 the tool frame
# moves, holding its orientation, 0.45 m along the line from joint 2 to joint 6 at q0 (the
# shoulder-to-wrist direction), which stretches the arm to the edge of its workspace, where the
# 6x7 GJM loses rank, and on ~30 mm past it. Gains, rates and drives as arm7_reach, with the
# null-space term below.
# `freefloat-singularity sim/scenarios/arm7_singular.yaml --out DIR`.
name: arm7_singular
robot: ../robots/arm7_satellite.urdf
end_effector: tool
# Seven joints at 1 kHz need more than one classic 1 Mbit/s bus: three, as sim/buses/arm7_fd.yaml
# is the one-bus CAN FD alternative (`freefloat run ... --bus-file sim/buses/arm7_fd.yaml`).
bus: ../buses/arm7_three_classic.yaml

initial:
  base_position: [0, 0, 0]
  base_attitude_wxyz: [1, 0, 0, 0]
  q_deg: [10, 40, -15, -70, 20, 60, -30]   # as arm7_reach: sigma_min(J*) far from 0
  dq: [0, 0, 0, 0, 0, 0, 0]

path:
  displacement: [0.156, 0.099, 0.41]  # m, Sigma_I: 0.45 m along joint 2 -> joint 6 at q0, past reach
  duration: 5
  orientation: hold

gains:
  kp: 2000
  ko: 40
  k_lv: [800, 800, 800]
  k_av: [15, 15, 15]
  alpha_l: 0.8
  alpha_a: 0.8
  beta_l: 0.3
  beta_a: 0.3
  # The null-space term (firmware/control/null_space.hpp): the damped dynamically consistent
  # projection. Without it the arm's self-motion, and its motion along the direction Sigma_E loses
  # near the stretched configuration, is undamped: the run ran into the drive velocity limits and
  # ended in safe hold. k = 20 1/s (T k = 0.2); Lambda is damped where an eigenvalue of
  # Lambda^-1 = J H*^-1 J^T falls below 0.01 (an effective mass above 100 kg; 98 kg at q0).
  null_space:
    form: projected
    damping: [20, 20, 20, 20, 20, 20, 20]
    singular_eigenvalue: 0.01

rates:
  outer_period: 0.01
  inner_period: 0.001
  physics_dt: 1.0e-4

mode: velocity                      # RMRC commands velocities

drives:
  velocity_drive: ideal
  # torque_limit omitted: the URDF effort limits (320, 320, 176, 176, 110, 40, 40 N m)
  # PI gains: rough guesses, kp ~ 200 rad/s x the joint's inertia, ki = 100 kp.
  pi_kp: [8000, 8000, 1000, 3000, 200, 200, 20]
  pi_ki: [8.0e5, 8.0e5, 1.0e5, 3.0e5, 2.0e4, 2.0e4, 2000]

duration: 8

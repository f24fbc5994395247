# arm7_reach as a position-only task: the tool point moves by (0.2, -0.15, 0.1) m over 5 s and
# its orientation is left free (task_rows vx, vy, vz), which leaves the 7 joints a 4-D null space.
# The reaction null-space option uses it to keep the base's attitude still: the arm moves in the
# null space of the coupling between joint rates and base angular velocity as well.
# Gains are sized from the operational-space inertia Λ = (J* H*⁻¹ J*ᵀ)⁻¹ at q0: its linear
# eigenvalues are 42..90 kg and its angular ones 0.31..11.7 kg m². k_p = 2000, K_LV = 800 give
# ω ≈ 5 rad/s with K_LV·T/Λ_min ≈ 0.2 (the 100 Hz law stays far from its stability limit); k_o = 40,
# K_AV = 15 keep K_AV·T/Λ_min ≈ 0.5 on the stiffest wrist axis.
name: arm7_reach_position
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
  displacement: [0.2, -0.15, 0.1]    # m, Sigma_I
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
  task_rows: [vx, vy, vz]
  null_space:
    form: projected
    damping: [20, 20, 20, 20, 20, 20, 20]
    singular_eigenvalue: 0.01
    reaction:
      attitude_gain: 5.0    # 1/s: turns the base back to its attitude at the path's start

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

duration: 8

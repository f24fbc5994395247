# The paper scenario with every plant dispersion switched on (docs/notes/plant-dispersions.md): the
# firmware's model is the paper's, the simulated plant has joint friction, the navigation node
# reports a biased, noisy solution, and every frame on the virtual bus is ready up to 20 us late.
# A CAN run (--bus virtual, the default): the direct run has no navigation node and no bus and
# refuses the navigation errors and the jitter.
name: paper_dispersed
robot: ../robots/paper_planar.urdf   # relative to this file
end_effector: poi                    # URDF link whose frame is Sigma_E

initial:
  base_position: [0, 0, 0]           # origin of Sigma_B in Sigma_I, m (base CoM at the origin)
  base_attitude_wxyz: [1, 0, 0, 0]   # Sigma_B aligned with Sigma_I
  q_deg: [45, -90, 45]
  dq: [0, 0, 0]                      # rad/s; the base twist makes the total momentum zero

path:
  displacement: [-1.5, 1.5, 0]       # m, Sigma_I
  duration: 10                       # t_f, s
  orientation: hold                  # omega_Ed = 0

gains:                               # Eq. (2), as in the paper
  kp: 50000
  ko: 50000
  k_lv: [5000, 5000, 5000]           # diag(K_LV)
  k_av: [5000, 5000, 5000]           # diag(K_AV)
  alpha_l: 0.8
  alpha_a: 0.8
  beta_l: 0.3
  beta_a: 0.3

rates:
  outer_period: 0.01                 # T, s (Eq. (2))
  inner_period: 0.001                # T1, s (Eq. (5)); T = 10 T1
  physics_dt: 5.0e-4                 # RK4 step, s (the PI drive runs its own 10 kHz loop inside)

mode: torque                         # torque | velocity

drives:
  velocity_drive: ideal              # ideal | pi (used in velocity mode)
  torque_limit: [1.0e5, 1.0e5, 1.0e5]  # N m, generous (the URDF effort limits)
  # PI velocity loop (velocity_drive: pi, or `freefloat run --drive pi`), at the physics rate.
  # Eq. (5) assumes the drive realises each 1 ms velocity step, so the loop's bandwidth must be
  # about 1/T1: kp = 1000 rad/s x H*_ii at q0 (H* diag = 1441, 1204, 420 kg m^2), ki = 50 kp.
  # Measured: at 200 rad/s the arm falls behind and diverges; at 3000 rad/s the 10 kHz discrete
  # loop is unstable on H*'s smallest eigenvalue (109 kg m^2).
  pi_kp: [1.441e6, 1.204e6, 4.20e5]  # N m s/rad
  pi_ki: [7.205e7, 6.02e7, 2.10e7]   # N m/rad
  # Joint friction of the plant: tau_f = -b dq - f_c tanh(dq / v_s).
  friction_viscous: [50, 50, 20]     # b, N m s/rad
  friction_coulomb: [5, 5, 2]        # f_c, N m
  friction_velocity_scale: 1.0e-3    # v_s, rad/s

duration: 15                         # simulated time, s

# The navigation node's errors, added to each 100 Hz sample before it is encoded; the per-sample
# standard deviation is density x sqrt(100 Hz) = 10 x density.
navigation:
  position_bias: [2.0e-4, -1.0e-4, 0]        # m, Sigma_I
  attitude_bias: [0, 0, 5.0e-5]              # rad, rotation vector in Sigma_B
  velocity_bias: [0, 0, 0]                   # m/s
  angular_velocity_bias: [0, 0, 1.0e-6]      # rad/s
  position_noise_density: 1.0e-5             # m/sqrt(Hz): 0.1 mm per sample
  attitude_noise_density: 1.0e-6             # rad/sqrt(Hz)
  velocity_noise_density: 1.0e-6             # m/s/sqrt(Hz)
  angular_velocity_noise_density: 1.0e-7     # rad/s/sqrt(Hz)
  seed: 1

# Every frame a node hands to a virtual bus is ready a uniform [0, 20] us later (its software latency).
bus_jitter_us: 20
bus_jitter_seed: 1

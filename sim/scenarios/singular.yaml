# The singularity scenario: the paper's planar robot and gains, with a path that drives
# the arm through its stretched-out configuration, where the GJM J* (task rows v_x, v_y, w_z) is
# singular. From q0 = (45, -90, 45) deg the object's CoM (Sigma_E) moves radially outward, along
# +x of Sigma_I, by 1.5 m over 10 s, holding its orientation. Links 1 and 2 are fully stretched
# (q2 = 0) after about 1.35 m (the base recoils as the arm reaches out), at t ~ 7.5 s while the
# desired speed is still 0.16 m/s; the rest of the path lies out of reach.
# `freefloat-singularity sim/scenarios/singular.yaml --out DIR` runs it with the transpose law
# (velocity and torque input) and with the RMRC baseline; `freefloat run` runs it like any other.
name: singular
robot: ../robots/paper_planar.urdf   # velocity limit 2 rad/s per joint: the baseline's clip
end_effector: poi

initial:
  base_position: [0, 0, 0]
  base_attitude_wxyz: [1, 0, 0, 0]
  q_deg: [45, -90, 45]               # as in the paper: sigma_min(J*) = 0.47
  dq: [0, 0, 0]

path:
  displacement: [1.5, 0, 0]          # m, Sigma_I: radially outward, past full reach
  duration: 10                       # t_f, s
  orientation: hold

gains:                               # Eq. (2), the paper's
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
  physics_dt: 1.0e-4

mode: velocity                       # RMRC commands velocities: velocity input is the fair comparison

drives:
  velocity_drive: ideal
  torque_limit: [1.0e5, 1.0e5, 1.0e5]

duration: 15

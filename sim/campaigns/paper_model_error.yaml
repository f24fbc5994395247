# The paper scenario under model error: the plant's grasped object is not the one the firmware's
# model holds. Its mass and inertia are within ±20 % of the nominal 100 kg and 200 kg m² (normal,
# sd 10 %, truncated at ±20 %), its centre of mass is up to 0.2 m from where the model puts it
# (uniform in a ±0.1414 m square in the plane: at most 0.2 m off), and the navigation solution has
# white noise and a bias. The firmware keeps the nominal model. Each run is flown in both input
# modes, so the difference between the modes is taken run by run: the paper's claim that velocity
# input performs like torque input, tested away from the nominal point.
#   freefloat campaign plan sim/campaigns/paper_model_error.yaml --runs 10000 --seed 1 --out out/campaigns/model_error
#   freefloat campaign run out/campaigns/model_error --jobs 2
#   freefloat campaign report out/campaigns/model_error
name: paper_model_error
scenario: ../scenarios/paper.yaml
modes: [torque, velocity]
drive: ideal
bus: virtual
sampling: latin_hypercube
parameters:
  link.object.mass_factor: {dist: normal, mean: 1.0, sd: 0.1, min: 0.8, max: 1.2}
  link.object.inertia_factor: {dist: normal, mean: 1.0, sd: 0.1, min: 0.8, max: 1.2}
  link.object.com_x: {dist: uniform, min: -0.1414, max: 0.1414}
  link.object.com_y: {dist: uniform, min: -0.1414, max: 0.1414}
  # A star tracker and GNSS-class solution: 1 mm, 0.1 mrad, 0.1 mm/s, 0.01 mrad/s per sample at
  # 100 Hz (sigma = density x 10), and a bias of up to 2 mm and 0.5 mrad per axis.
  nav.position_noise: {dist: uniform, min: 0.0, max: 1.0e-4}
  nav.attitude_noise: {dist: uniform, min: 0.0, max: 1.0e-5}
  nav.velocity_noise: {dist: uniform, min: 0.0, max: 1.0e-5}
  nav.angular_velocity_noise: {dist: uniform, min: 0.0, max: 1.0e-6}
  nav.position_bias_x: {dist: uniform, min: -0.002, max: 0.002}
  nav.position_bias_y: {dist: uniform, min: -0.002, max: 0.002}
  nav.attitude_bias_z: {dist: uniform, min: -5.0e-4, max: 5.0e-4}
requirements:
  max_position_error_m: 0.03          # twice the nominal run's 15.5 mm
  position_error_at_tf_m: 0.005
  torque_within_limits: true
  velocity_within_limits: true
  final_mode: nominal

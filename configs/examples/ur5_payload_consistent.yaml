# The twin of ur5_payload.yaml with physically consistent estimates: the body's ten
# parameters are estimated as its log-Cholesky parameters (Rucker and Wensing, 2022), so
# every estimate is a body with a positive definite pseudo-inertia. With parametrization:
# standard the estimate leaves the consistent set within 0.12 s and stays out of it
# (pfollow run prints it; docs/identification.md compares the two).
description: "UR5 (3 joints), helix, adaptive on the 10 parameters of the last body, 2 kg payload, log-Cholesky estimates"
robot:
  example: ur5
  frame: tool0
  locked_joints: {wrist_1_joint: -1.5708, wrist_2_joint: -1.5708, wrist_3_joint: 0.0}
path:
  kind: helix
  radius: 0.45
  pitch: 0.2
timing:
  kind: constant_speed
  speed: 0.05
controller:
  kinematic:
    Kp: 1.0
  dynamic:
    kind: adaptive
    Kd: 50.0
    parametrization: log_cholesky   # every estimate a consistent body (docs/identification.md)
    unknown: [forearm_link]
    Gamma: 0.5                      # on theta (dimensionless: logs and ratios)
    initial_estimates: nominal   # the arm's values without the payload
plant:
  payload:
    mass: 2.0
    com: [0.0, 0.0, 0.05]
simulation:
  duration: 30.0
  dt: 0.001
  integrator: euler
  control: sampled
  q0: [-0.2294, -1.0603, 1.9097]
output:
  record_every: 10

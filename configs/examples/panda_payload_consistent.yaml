# The twin of panda_payload.yaml with physically consistent estimates: the body's ten
# parameters are estimated as its log-Cholesky parameters (Rucker and Wensing, 2022), so
# every estimate is a body with a positive definite pseudo-inertia. With parametrization:
# standard the estimate leaves the consistent set within 0.12 s and stays out of it
# (pfollow run prints it; docs/identification.md compares the two).
description: "Panda (joints 1, 2, 4), helix, adaptive on the 10 parameters of the last body, 1 kg payload, log-Cholesky estimates"
robot:
  example: panda
  frame: panda_hand_tcp
  locked_joints:
    panda_joint3: 0.0
    panda_joint5: 0.0
    panda_joint6: 1.8
    panda_joint7: 0.785
    panda_finger_joint1: 0.02
    panda_finger_joint2: 0.02
path:
  kind: helix
  radius: 0.4
  pitch: 0.2
  origin: [0.0, 0.0, 0.35]
timing:
  kind: constant_speed
  speed: 0.05
controller:
  kinematic:
    Kp: 1.0
  dynamic:
    kind: adaptive
    Kd: 30.0
    parametrization: log_cholesky   # every estimate a consistent body (docs/identification.md)
    unknown: [panda_link4]
    Gamma: 0.5                      # on theta (dimensionless: logs and ratios)
    initial_estimates: nominal   # the arm's values without the payload
plant:
  payload:
    mass: 1.0
    com: [0.0, 0.0, 0.0]
simulation:
  duration: 30.0
  dt: 0.001
  integrator: euler
  control: sampled
  q0: [0.0, -0.321, -2.2759]
output:
  record_every: 10

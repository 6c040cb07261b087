# The twin of panda_payload.yaml with Slotine and Li's composite adaptation: eq. (37) plus the
# prediction error of the filtered power, dE/dt = q_dot^T u (docs/identification.md),
# which corrects the estimates through the energy as well as through e_dot.
description: "Panda (joints 1, 2, 4), helix, adaptive on the 10 parameters of the last body, 1 kg payload, composite adaptation"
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
    kind: composite
    Kd: 30.0
    parametrization: standard
    unknown: [panda_link4]
    Gamma: 2.0
    filter_bandwidth: 1.0       # lambda [1/s] of the power filter
    prediction_gain: 10000.0    # kappa [1/W]; ten times more makes this Euler loop unstable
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

# The twin of ur5_payload.yaml with Slotine and Li's composite adaptation: eq. (37) plus the
# prediction error of the filtered power, dE/dt = q_dot^T u (docs/identification.md),
# which corrects the estimates through the energy as well as through e_dot.
description: "UR5 (3 joints), helix, adaptive on the 10 parameters of the last body, 2 kg payload, composite adaptation"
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
    kind: composite
    Kd: 50.0
    parametrization: standard
    unknown: [forearm_link]
    Gamma: 2.0
    filter_bandwidth: 5.0       # lambda [1/s] of the power filter
    prediction_gain: 1000.0    # kappa [1/W]; ten times more makes this Euler loop unstable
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

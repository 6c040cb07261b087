# Franka Panda, all seven arm joints on a 3-D path (the fingers locked): four more joints than
# the task, resolved by the right inverse of the position Jacobian plus a motion in its null
# space that keeps every joint towards the middle of its range (the default objective,
# written out here). The adaptive controller estimates the 10 standard inertial parameters of
# the last moving body, which carries an unknown 1 kg payload; q0 is found by pfollow.
description: "Panda (7 joints, redundant), helix, null space away from the joint limits, adaptive on the last body, 1 kg payload"
robot:
  example: panda
  frame: panda_hand_tcp
  locked_joints:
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
    null_space:
      - {kind: joint_limits, weight: 1.0}   # [rad/s] at a limit
  dynamic:
    kind: adaptive
    Kd: [20.0, 20.0, 20.0, 20.0, 4.0, 4.0, 0.8]   # light wrist: dt lambda_max(M^-1 Kd) = 1.45
    parametrization: standard
    unknown: [panda_link7]
    Gamma: 20.0   # the payload is on the light wrist: fast adaptation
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
output:
  record_every: 10

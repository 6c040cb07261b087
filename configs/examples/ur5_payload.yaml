# UR5 (wrist locked: shoulder and elbow follow the position path) carrying an unknown 2 kg
# payload at the tool. The adaptive controller (eqs. 36-37) estimates all 10 standard
# inertial parameters of the last moving body (the forearm with the locked wrist merged into
# it), starting from the nominal model's values.
description: "UR5 (3 joints), helix, adaptive on the 10 parameters of the last body, 2 kg payload"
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
    parametrization: standard
    unknown: [forearm_link]
    Gamma: 2.0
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

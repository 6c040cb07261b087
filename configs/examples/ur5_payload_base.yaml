# The twin of ur5_payload.yaml that adapts every body at once: the 30 standard parameters of
# the three moving bodies act in only 15 combinations (pfollow inspect ur5 --identifiable
# shows them; docs/identification.md), so the adaptive law estimates those base parameters,
# and no estimate can drift in a direction no motion sees. With parametrization: standard
# and the same unknown list, 15 directions of the 30 estimates are never corrected.
description: "UR5 (3 joints), helix, adaptive on the base parameters of all bodies, 2 kg payload"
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
    parametrization: base
    unknown: [shoulder_link, upper_arm_link, forearm_link]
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

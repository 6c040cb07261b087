# UR5 from example-robot-data, its wrist locked so that the shoulder and elbow joints follow a
# helix about the base axis with the tool's position (a 3-D task, non-redundant). The meshes
# ship with example-robot-data; `pfollow view` shows them.
description: "UR5 (wrist locked), helix of radius 0.45 m, non-adaptive controller"
robot:
  example: ur5
  frame: tool0
  locked_joints: {wrist_1_joint: -1.5708, wrist_2_joint: -1.5708, wrist_3_joint: 0.0}
path:
  kind: helix
  radius: 0.45
  pitch: 0.2
timing:
  kind: polynomial
  coefficients: [0.0, 0.05]
controller:
  kinematic:
    Kp: 1.0
  dynamic:
    kind: non_adaptive
    Kd: 50.0
simulation:
  duration: 20.0
  dt: 0.001
  q0: [-0.2294, -1.0603, 1.9097]   # tool 3 cm outside and 4 cm above r(0)
output:
  record_every: 10

# UR5 with all 6 joints: the tool follows the helix and keeps its axes at a fixed rotation of
# the path frame [T, N, B] (a 6-D task, orientation error on SO(3)). An unknown 2 kg payload
# hangs at the tool; the adaptive controller estimates all 10 standard inertial parameters of
# the last body (wrist 3) from the nominal values. The wrist joints are light (M ~ 0.02-0.25
# kg m^2), so they get less damping than the shoulder and elbow.
description: "UR5 (6 joints), helix with tool orientation, adaptive on the last body, 2 kg payload"
robot:
  example: ur5
  frame: tool0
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
    orientation:
      mode: path_frame
      rotation: [2.35, -0.05, 2.9]    # tool axes relative to [T, N, B] (roll, pitch, yaw)
  dynamic:
    kind: adaptive
    Kd: [20.0, 20.0, 10.0, 1.0, 1.0, 0.2]
    parametrization: standard
    unknown: [wrist_3_link]
    Gamma: 5.0
    initial_estimates: nominal
plant:
  payload:
    mass: 2.0
    com: [0.0, 0.0, 0.05]
simulation:
  duration: 20.0
  dt: 0.001
  integrator: euler
  control: sampled
  q0: [-0.2294, -1.0603, 1.9097, -1.5708, -1.5708, 0.0]
output:
  record_every: 10

# Franka Panda, all seven arm joints, on the helix of panda_redundant.yaml with the hand's axes
# held at a fixed rotation of the path frame [T, N, B] (its x along the path, its approach
# axis down the binormal): a 6-D task, one joint more. The null space keeps the joints off
# their limits (with a constant orientation instead, joint 7 would have to unwind the arm's
# turn about the helix and pass its limit at t = 24.3 s: `pfollow plan` says so). The adaptive
# controller estimates the 10 standard inertial parameters of link 7, which carries an unknown
# 1 kg payload; q0 is found by pfollow (at rest in the null space).
description: "Panda (7 joints), helix with the hand pointing down, adaptive on the last body, 1 kg payload"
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
  kind: trapezoidal
  distance: 1.5
  v_max: 0.05
  a_max: 0.05
controller:
  kinematic:
    Kp: 1.0
    orientation:
      mode: path_frame
      rotation: [3.141592653589793, 0.0, 0.0]   # tool (x, y, z) = (T, -N, -B)
    null_space:
      - {kind: joint_limits, weight: 1.0}
  dynamic:
    kind: adaptive
    Kd: [20.0, 20.0, 20.0, 20.0, 4.0, 4.0, 0.8]
    parametrization: standard
    unknown: [panda_link7]
    Gamma: 20.0
    initial_estimates: nominal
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

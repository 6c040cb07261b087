# Franka Panda, all seven arm joints on the helix of panda_redundant.yaml, under a ball that the
# elbow (link 4) hits when the null space only keeps the joints off their limits: the plan and
# the run find link 4 19 mm into it. With the clearance term the arm moves its elbow away in the
# null space, the tool still on the path: at least 52 mm from the ball along the whole run, the
# path error below 2e-6 m (docs/redundancy.md). The arm starts at rest where its null-space flow
# stops (q0 found by pfollow); the trapezoidal law starts from rest too.
description: "Panda (7 joints), helix under a ball: the clearance term keeps the elbow away"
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
    null_space:
      - {kind: joint_limits, weight: 1.0}
      - {kind: clearance, weight: 1.0, distance: 0.1}   # within 10 cm of the ball
  dynamic:
    kind: non_adaptive
    Kd: [20.0, 20.0, 20.0, 20.0, 4.0, 4.0, 0.8]
scene:
  obstacles:
    - {kind: sphere, name: ball, radius: 0.19, position: [0.0, 0.0, 0.9]}
simulation:
  duration: 30.0
  dt: 0.001
  integrator: euler
  control: sampled
output:
  record_every: 10

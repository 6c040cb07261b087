# Franka Panda, all seven arm joints on the helix of panda_redundant.yaml, in a scene: a table
# under the base and a ball 5 cm above the path, where the hand following the path must hit
# it. `pfollow plan` reports the contact (the hand and the fingers against the ball:
# the pairs, s, and when s_d reaches it); `pfollow check` warns; the run records the smallest
# distance to the obstacles at every sample and passes through the ball (the plant has no
# contacts). The joint-limit objective moves the arm in the null space; q0 is found by pfollow.
description: "Panda (7 joints), helix, a ball 5 cm above the path: the plan reports the contact"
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
  kind: trapezoidal   # 0.05 m/s after a 1-s ramp: the arm starts at rest on the path
  distance: 1.5
  v_max: 0.05
  a_max: 0.05
controller:
  kinematic:
    Kp: 1.0
    null_space:
      - {kind: joint_limits, weight: 1.0}
  dynamic:
    kind: non_adaptive
    Kd: [20.0, 20.0, 20.0, 20.0, 4.0, 4.0, 0.8]
scene:
  obstacles:
    - {kind: sphere, name: ball, radius: 0.05, position: [0.0, 0.4, 0.45]}
    - {kind: box, name: table, size: [1.2, 1.2, 0.04], position: [0.0, 0.0, -0.03]}
simulation:
  duration: 30.0
  dt: 0.001
  integrator: euler
  control: sampled
output:
  record_every: 10

# The SO-100, a 5-joint hobby arm (example-robot-data's so100, its gripper locked), on a small
# helix in front of it: five joints for a 3-D task, resolved by the right inverse of the
# position Jacobian plus a null-space motion that keeps the joints off their limits. The
# joint and the link named `gripper` are told apart when the jaw is locked (pfollow renames
# the joint `gripper_joint`). Non-adaptive, on the exact model; q0 is found by pfollow.
description: "SO-100 (5 joints, redundant on a 3-D path), small helix, non-adaptive"
robot:
  example: so100
  frame: gripper
  locked_joints: {gripper: 0.0}
path:
  kind: helix
  radius: 0.04
  pitch: 0.03
  origin: [0.0, -0.2, 0.17]
timing:
  kind: trapezoidal   # 0.02 m/s after a 1-s ramp, from rest
  distance: 0.5
  v_max: 0.02
  a_max: 0.02
controller:
  kinematic:
    Kp: 1.0
    null_space:
      - {kind: joint_limits, weight: 0.5}
  dynamic:
    kind: non_adaptive   # Kd by default: in proportion to the arm's mass matrix
simulation:
  duration: 20.0
  dt: 0.001
  integrator: euler
  control: sampled
output:
  record_every: 10

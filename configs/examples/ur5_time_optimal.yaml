# UR5 (wrist locked) along the helix of ur5_position.yaml, timed by the fastest s_d(t) that its
# URDF limits allow: joint speeds up to the URDF's `velocity`, torques of the controller's model
# up to 80 % of the URDF's `effort` (20 % is left to the feedback), from rest to rest over 2 m
# of path (toppra, docs/planning.md). The tool starts on the path at s = 0 and the plant equals
# the model, so the run's torques are the profile's plus the feedback: `pfollow run` reports
# the traversal time and the largest ratio of the torques and joint speeds to their limits.
description: "UR5 (3 joints), helix, time-optimal timing within the URDF's limits"
robot:
  example: ur5
  frame: tool0
  locked_joints: {wrist_1_joint: -1.5708, wrist_2_joint: -1.5708, wrist_3_joint: 0.0}
path:
  kind: helix
  radius: 0.45
  pitch: 0.2
timing:
  kind: time_optimal
  distance: 2.0               # [m] of path from the foot point of q0
  velocity_limits: urdf       # 3.15 rad/s
  torque_limits: urdf         # 150 N m
  torque_margin: 0.8
  start_speed: 0.0
  end_speed: 0.0
  grid: 200
controller:
  kinematic:
    Kp: 5.0
  dynamic:
    kind: non_adaptive
    Kd: 50.0
plant:
  torque_limits: urdf         # the actuators saturate at the URDF's effort
simulation:
  duration: 3.0
  dt: 0.001
  integrator: rk4
  control: sampled
  q0: [-0.2449985145, -1.003982184, 1.9717436147]   # the tool on the path at s = 0
output:
  record_every: 1

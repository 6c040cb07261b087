# The paper's RTR arm on its helix (eq. 60), timed by the fastest s_d(t) that its URDF limits
# allow (joint speeds 3 rad/s, 1 m/s, 3 rad/s; torques of the model up to 80 % of 500 N m,
# 1000 N, 500 N m) from rest to rest over 3 m of path (toppra, docs/planning.md). The tool
# starts on the path at s = 0 and the plant equals the model.
description: "RTR, the paper's helix, time-optimal timing within the URDF's limits"
robot:
  urdf: ../../urdf/rtr.urdf
  frame: tool
path:
  kind: helix
  radius: 1.0
  pitch: 6.283185307179586
timing:
  kind: time_optimal
  distance: 3.0
  torque_margin: 0.8
controller:
  kinematic:
    Kp: 5.0
  dynamic:
    kind: non_adaptive
    Kd: 100.0
plant:
  torque_limits: urdf
simulation:
  duration: 6.0
  dt: 0.001
  integrator: rk4
  control: sampled
  q0: [0.0, -0.9949874377, 1.4706289057]   # the tool on the path at s = 0
output:
  record_every: 1

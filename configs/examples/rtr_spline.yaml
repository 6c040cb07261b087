# The RTR follows a spline through 8 points (an arc of radius 1.2 m with a vertical wave) to
# its end, with the parallel-transport (Bishop) frame, at constant speed. s_d is held at the
# end of the path once reached.
description: "RTR, spline path with the parallel-transport frame, followed to its end"
robot:
  urdf: ../../urdf/rtr.urdf
  frame: tool
path:
  kind: spline
  frame: parallel
  points:
    - [1.2, 0.0, 0.1]
    - [1.1824, 0.2047, 0.1492]
    - [1.1302, 0.4034, 0.1857]
    - [1.0448, 0.5903, 0.2]
    - [0.9288, 0.7599, 0.1884]
    - [0.7855, 0.9072, 0.154]
    - [0.6193, 1.0279, 0.1056]
    - [0.4348, 1.1184, 0.0557]
timing:
  kind: constant_speed
  speed: 0.2
controller:
  kinematic:
    Kp: 1.0
  dynamic:
    kind: non_adaptive
    Kd: 50.0
simulation:
  duration: 12.0
  dt: 0.005
  q0: [0.0, -0.8174, 1.2451]   # tool 2 cm out and 3 cm above r(0)
output:
  record_every: 2

# The spline of rtr_spline.yaml timed by the governed law to rest at its end: s_d' up to
# 0.5 m/s, as fast as the URDF's effort limits allow online (the plant clips to them too),
# under the time-optimal profile and the terminal ceiling (docs/planning.md).
description: "RTR, spline path, governed path speed to rest at its end within the URDF effort limits"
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
  kind: governed
  speed: 0.5                  # [m/s] the nominal path speed
  distance: 1.45761           # [m] from the foot point of q0 (s0 = 7.1 mm) to the spline's end
  torque_limits: urdf
controller:
  kinematic:
    Kp: 1.0
  dynamic:
    kind: non_adaptive
    Kd: 50.0
plant:
  torque_limits: urdf
simulation:
  duration: 3.3
  dt: 0.002
  q0: [0.0, -0.8174, 1.2451]   # tool 2 cm out and 3 cm above r(0)
output:
  record_every: 1

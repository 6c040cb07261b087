# Derived but not simulated in the paper: the non-adaptive controller (eq. 32) with the full
# model known, on the set-up of section 9.1.
description: "Non-adaptive controller (eq. 32), helix, s_d = t/10"
robot:
  urdf: ../../urdf/rtr.urdf
  frame: tool
path:
  kind: helix          # eq. (60): r(s) = (cos(s/sqrt2), sin(s/sqrt2), s/sqrt2)
  radius: 1.0
  pitch: 6.283185307179586
timing:
  kind: polynomial
  coefficients: [0.0, 0.1]      # eq. (61): s_d = t / 10
controller:
  kinematic:
    Kp: 0.05
    form: orthogonal
    offsets: [0.0, 0.0]         # q2d = q3d = 0
  dynamic:
    kind: non_adaptive
    Kd: 100.0
simulation:
  duration: 100.0
  dt: 0.001
  integrator: rk4
  control: continuous
  # The paper gives no initial state. The tool starts off the path, inside the helix
  # (q2 > 0) and above it (q3 > 0), at rest.
  q0: [0.0, -0.9, 1.5]
output:
  record_every: 10

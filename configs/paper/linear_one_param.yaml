# The paper's first experiment (section 9.1, Figs. 4-5): linear timing law, one unknown
# parameter a5 = g m3 l3 / 2, adaptive controller (eqs. 36-37, 62-66).
description: "Paper Fig. 4-5: helix, s_d = t/10, a5 unknown"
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
    kind: adaptive
    Kd: 100.0
    parametrization: paper_rtr
    unknown: [a5]
    Gamma: 800.0
    # The paper does not give a_hat(0); we start from a 50 % underestimate, a5_hat(0) = a5 / 2.
    initial_estimates: [49.05]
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

# The paper's third experiment (section 9.2, Figs. 8-10): square timing law, two unknown
# parameters a4 = m2 + m3 and a5 = g m3 l3 / 2, adaptive controller (eqs. 36-37, 67-71).
description: "Paper Figs. 8-10: helix, s_d = 0.1 t - 0.0001 t^2, a4 and a5 unknown"
robot:
  urdf: ../../urdf/rtr.urdf
  frame: tool
path:
  kind: helix          # eq. (60): r(s) = (cos(s/sqrt2), sin(s/sqrt2), s/sqrt2)
  radius: 1.0
  pitch: 6.283185307179586
timing:
  kind: polynomial
  coefficients: [0.0, 0.1, -0.0001]   # eq. (71): s_d = 0.1 t - 0.0001 t^2
controller:
  kinematic:
    Kp: 0.05
    form: orthogonal
    offsets: [0.0, 0.0]         # q2d = q3d = 0
  dynamic:
    kind: adaptive
    Kd: 100.0
    parametrization: paper_rtr
    unknown: [a4, a5]
    Gamma: 800.0                # Gamma = 800 I, as in the paper
    # The paper does not give a_hat(0); we start from 50 % underestimates (a = (40, 98.1)).
    initial_estimates: [20.0, 49.05]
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

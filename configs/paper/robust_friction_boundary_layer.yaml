# Derived but not simulated in the paper: the robust controller (eq. 49) with a5 unknown
# against a structural disturbance of known bound (Assumption 1): Coulomb friction in every
# joint plus a bounded periodic torque. A = ||(5, 20, 5)|| + ||(2, 5, 2)|| = 26.95, so
# Ks = 28 >= A + epsilon (eq. 55). Sampled control at 1 kHz, as a real controller would run.
# sign(e_dot) is replaced by sat(e_dot / phi), phi = 0.01: 40x less chattering, and e_dot ends in a
# band of width of order phi instead of converging to zero.
description: "Robust controller (eq. 49) with a boundary layer, friction + periodic torque"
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
    kind: robust
    Kd: 100.0
    Ks: 28.0
    boundary_layer: 0.01
    parametrization: paper_rtr
    unknown: [a5]
    Gamma: 800.0
    initial_estimates: [49.05]
plant:
  friction:
    coulomb: [5.0, 20.0, 5.0]      # [N m, N, N m]
  external_torque:
    amplitude: [2.0, 5.0, 2.0]
    frequency: 0.5                 # [Hz]
simulation:
  duration: 100.0
  dt: 0.001
  integrator: euler
  control: sampled
  # The paper gives no initial state. The tool starts off the path, inside the helix
  # (q2 > 0) and above it (q3 > 0), at rest.
  q0: [0.0, -0.9, 1.5]
output:
  record_every: 10

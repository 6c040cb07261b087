# The UR5 payload example (ur5_payload.yaml) with its adaptation guarded
# (controller.dynamic.guard, docs/theory.md "Guarded adaptation"). The helix excites the
# forearm's x first moment poorly: unguarded, its estimate goes the wrong way (to -0.49 kg m
# for a true +0.26). A box from what a user knows before the run (the arm's 4.9 kg plus a
# payload of at most 3 kg; first moments and products of inertia within a few tenths) keeps
# the estimates physical; a dead zone stops adapting once |e_dot| is below 2 mrad/s.
description: "UR5 (3 joints), helix, 2 kg payload, adaptive law with projection and dead zone"
robot:
  example: ur5
  frame: tool0
  locked_joints: {wrist_1_joint: -1.5708, wrist_2_joint: -1.5708, wrist_3_joint: 0.0}
path:
  kind: helix
  radius: 0.45
  pitch: 0.2
timing:
  kind: constant_speed
  speed: 0.05
controller:
  kinematic:
    Kp: 1.0
  dynamic:
    kind: adaptive
    Kd: 50.0
    parametrization: standard
    unknown: [forearm_link]
    Gamma: 2.0
    initial_estimates: nominal
    guard:
      projection:
        bounds:
          forearm_link.m: [4.9, 7.9]          # [kg]: the arm, plus at most 3 kg
          forearm_link.mc_x: [-0.3, 0.3]      # [kg m]
          forearm_link.I_xy: [-0.2, 0.2]      # [kg m^2]
          forearm_link.I_xz: [-0.2, 0.2]
        fraction: 2.0                          # the others: a_0 -/+ 2 |a_0|
      dead_zone: 0.002                         # [rad/s] on |v - theta_dot_ref|
plant:
  payload:
    mass: 2.0
    com: [0.0, 0.0, 0.05]
simulation:
  duration: 30.0
  dt: 0.001
  integrator: euler
  control: sampled
  q0: [-0.2294, -1.0603, 1.9097]
output:
  record_every: 10

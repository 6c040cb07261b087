# The UR5 payload example (ur5_payload.yaml) on a plant that is not the model, for 2,000 s
# (docs/plants.md): MuJoCo steps the true arm (the 2 kg payload, 0.05 kg m^2 of rotor
# inertia per joint, joint friction the model does not know), behind a real drive: encoders
# of 2^17 counts per turn with noise, the velocity differentiated and filtered at 100 Hz,
# one period of delay and a 100 Hz actuator. The path is a circle of 0.1 m beside the base,
# traversed again and again (every joint within its limits): it excites
# the forearm's parameters poorly, and the plain law's estimates wander under the noise. The
# box of ur5_payload_guarded.yaml keeps them physical (docs/theory.md, "Guarded adaptation").
description: "UR5 (3 joints), a 0.1-m circle for 2,000 s, 2 kg payload, MuJoCo with a real drive and sensor noise, adaptive law with projection"
robot:
  example: ur5
  frame: tool0
  locked_joints: {wrist_1_joint: -1.5708, wrist_2_joint: -1.5708, wrist_3_joint: 0.0}
path:
  kind: helix
  radius: 0.1
  pitch: 0.0
  origin: [0.35, 0.0, 0.0]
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
        fraction: 2.0
plant:
  physics: mujoco
  mujoco:
    integrator: RK4
  payload:
    mass: 2.0
    com: [0.0, 0.0, 0.05]
  armature: 0.05
  friction:
    viscous: 0.2
    coulomb: 0.5
    smoothing: 0.01
  sensors:
    position_resolution: 131072     # counts per turn
    position_noise: 1.0e-5          # [rad]
    velocity_noise: 1.0e-3          # [rad/s]
    velocity: differentiated
    velocity_cutoff: 100.0          # [Hz]
    seed: 1
  delay_samples: 1
  actuator:
    bandwidth: 100.0                # [Hz]
simulation:
  duration: 2000.0
  dt: 0.001
  integrator: rk4
  control: sampled
  # 0.1 rad of elbow from the q0 that pfollow finds on the circle's start: the tool starts
  # 47 mm off the path, as the payload example starts off its helix
  q0: [-0.245, -1.004, 2.072]
output:
  record_every: 10

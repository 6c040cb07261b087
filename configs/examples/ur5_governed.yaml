# UR5 (wrist locked) along the helix of ur5_position.yaml at up to 1.2 m/s, carrying an unknown
# payload 30 % as heavy as the model's forearm (with the locked wrist merged into it). The
# adaptive law (eqs. 36-37) estimates the forearm's 10 standard parameters from the nominal
# values; the actuators saturate at `plant.torque_limits`. The governed timing law makes s_d a
# state of the controller and chooses s_d'' online, the largest that keeps the law's torque u
# within `timing.torque_limits` (the same limits) on the current estimates, under the ceiling
# min(speed, the time-optimal profile of the nominal model): docs/planning.md, and
# benchmarks/governor.py for the comparison with constant speed and offline timing.
description: "UR5 (3 joints), helix, adaptive with an unknown payload, governed path speed"
robot:
  example: ur5
  frame: tool0
  locked_joints: {wrist_1_joint: -1.5708, wrist_2_joint: -1.5708, wrist_3_joint: 0.0}
path:
  kind: helix
  radius: 0.45
  pitch: 0.2
timing:
  kind: governed
  speed: 1.2                  # [m/s] the nominal path speed
  distance: 2.0               # [m] of path from the foot point of q0
  torque_limits: [342.151, 104.078, 25.958]   # [N m] as the plant's below
  torque_margin: 0.8          # the offline profile (the ceiling) plans with 80 % of them
  online_margin: 0.98         # u stays within 98 % of them online
  speed_gain: 20.0            # [1/s] s_d' back to its ceiling
controller:
  kinematic:
    Kp: 10.0
  dynamic:
    kind: adaptive
    Kd: 100.0
    parametrization: standard
    unknown: [forearm_link]
    Gamma: 30.0
    initial_estimates: nominal
plant:
  payload:
    mass: 1.47                # [kg] 30 % of the model's forearm (4.9 kg)
    com: [0.0, 0.0, 0.05]
  torque_limits: [342.151, 104.078, 25.958]
simulation:
  duration: 4.0
  dt: 0.001
  integrator: euler
  control: sampled
  q0: [-0.2449985145, -1.003982184, 1.9717436147]   # the tool on the path at s = 0
output:
  record_every: 1

# The governor of ur5_governed.yaml (the same arm, unknown payload, law and limits) on a finite
# path: a 0.6-m straight segment from the tool at q0, the whole of it, nominal 1.2 m/s. The
# terminal ceiling sqrt(2 D (s_end - s)) brings s_d to rest at the segment's end within the
# torque limits (docs/planning.md, "A finite path").
description: "UR5 (3 joints), a 0.6-m straight segment, adaptive with an unknown payload, governed path speed to rest at its end"
robot:
  example: ur5
  frame: tool0
  locked_joints: {wrist_1_joint: -1.5708, wrist_2_joint: -1.5708, wrist_3_joint: 0.0}
path:
  kind: line
  start: [0.45, 0.0, 0.0]     # [m] the tool at q0
  end: [0.45, 0.6, 0.0]
  frame: parallel             # a straight line has no Serret-Frenet frame
timing:
  kind: governed
  speed: 1.2                  # [m/s] the nominal path speed
  distance: 0.6               # [m] the whole segment: s_d comes to rest at its end
  torque_limits: [342.151, 104.078, 25.958]   # [N m] as the plant's below
  torque_margin: 0.8          # the offline profile (the ceiling) plans with 80 % of them
  online_margin: 0.98         # u stays within 98 % of them online
  speed_gain: 20.0            # [1/s] s_d' back to its ceiling
controller:
  kinematic:
    Kp: 10.0
  dynamic:
    kind: adaptive
    Kd: 200.0                 # twice the helix example's: the start and the stop within 1 mm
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
  duration: 1.0
  dt: 0.001
  integrator: euler
  control: sampled
  q0: [-0.2449985145, -1.003982184, 1.9717436147]   # the tool on the path at s = 0
output:
  record_every: 1

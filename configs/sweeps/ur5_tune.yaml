# pfollow tune: the UR5 example's Kp and Kd for the least RMS path error over 10 s, with no
# joint ever at its URDF torque limit.
base: ../examples/ur5_position.yaml
fixed: {plant.torque_limits: urdf, simulation.duration: 10.0}
search:
  controller.kinematic.Kp: {log_uniform: [0.1, 20.0]}
  controller.dynamic.Kd: {log_uniform: [5.0, 500.0]}
objective: {metric: rms_path_error, direction: minimize}
constraints:
  - {metric: status, equals: complete}
  - {metric: saturation_time_0, at_most: 0.0}
  - {metric: saturation_time_1, at_most: 0.0}
  - {metric: saturation_time_2, at_most: 0.0}
trials: 30
seed: 0

# The UR5 example (wrist locked, a 3-D task) with the URDF's torque limits, over a grid of the
# kinematic gain Kp and the damping Kd: which gains follow the helix without saturating.
base: ../examples/ur5_position.yaml
fixed: {plant.torque_limits: urdf, simulation.duration: 10.0}
combine: product
axes:
  controller.kinematic.Kp: {grid: [0.3, 1.0, 3.0, 10.0]}
  controller.dynamic.Kd: {grid: [10.0, 50.0, 200.0]}
metrics: [rms_path_error, final_path_error, saturation_time, max_torque, status, wall_time]
keep: summary

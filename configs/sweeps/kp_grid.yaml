# The paper's one-parameter run (20 s) over a grid of the kinematic gain Kp and three initial
# estimates of a5: how the path error and the estimate's error depend on them.
base: ../paper/linear_one_param.yaml
fixed: {simulation.duration: 20.0}
combine: product
axes:
  controller.kinematic.Kp: {grid: [0.05, 0.5, 2.0]}
  controller.dynamic.initial_estimates: {grid: [[0.0], [50.0], [150.0]]}
metrics: [rms_path_error, final_path_error, final_estimate_error, max_torque, status, wall_time]
keep: summary

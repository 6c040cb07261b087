# The paper's one-parameter run under 200 random initial estimates of a5 and payloads at the
# tool (the controller's model knows neither): the distribution of the final path errors,
# and how often the normal offset e2 ends with the other sign (docs/replication.md says it
# depends on the estimate). 200 runs of 100 s; about 30 s on 2 workers.
base: ../paper/linear_one_param.yaml
combine: zip
axes:
  controller.dynamic.initial_estimates[0]: {normal: [49.05, 30.0], samples: 200, seed: 1}
  plant.payload.mass: {uniform: [0.0, 2.0], samples: 200, seed: 2}
metrics: [final_path_error, final_normal_error, final_e2, final_e3, rms_path_error,
          final_estimate_error, max_torque, status, wall_time]
keep: summary

# The robust controller's boundary layer (docs/replication.md's table, made by one sweep):
# the width phi of sat(e_dot / phi) against the switching gain Ks, for the final errors and
# the torque.
base: ../paper/robust_friction_boundary_layer.yaml
combine: product
axes:
  controller.dynamic.boundary_layer: {grid: [0.0, 0.001, 0.003, 0.01, 0.03, 0.1]}
  controller.dynamic.Ks: {grid: [28.0, 56.0]}
metrics: [final_path_error, final_normal_error, rms_path_error, max_torque, status, wall_time]
keep: summary

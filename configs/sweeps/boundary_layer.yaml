# The robust controller's boundary layer (docs/replication.md's table, made by one sweep):
# the width phi of sat(e_dot / phi) against the switching gain Ks, for the final errors and
# the torque.
base: ../paper/robust_friction_boundary_layer.yaml
combine: product
axes:
  controller.dynamic.boundary_layer: {grid: [0.0, 0.002, 0.01, 0.05]}
  controller.dynamic.Ks: {grid: [28.0, 56.0]}
metrics: [final_normal_error, torque_variation, final_speed_error, final_e2, final_e3,
          final_path_error, rms_path_error, max_torque, status, wall_time]
keep: summary

/* ${NAME}_plant.h: the simulated arm of ${CONFIG} (its rigid-body model with the configured
 * payload, torque limits and disturbances), for software-in-the-
 * loop tests of ${NAME}. Not for the robot. */
#ifndef ${GUARD}_PLANT
#define ${GUARD}_PLANT

/* One period (${PERIOD} s) of the arm from (q, v) under the torque u, in place: semi-implicit
 * Euler on the compiled engine's model, or MuJoCo (plant.physics: mujoco). */
void ${P}plant_step(double t, double *q, double *v, const double *u);

#endif

/* ${NAME}_plant.h: the simulated arm of ${CONFIG} (the compiled engine's plant: its rigid-body
 * model with the configured payload, torque limits and disturbances), for software-in-the-
 * loop tests of ${NAME}. Not for the robot. */
#ifndef ${GUARD}_PLANT
#define ${GUARD}_PLANT

/* One period (${PERIOD} s) of semi-implicit Euler from (q, v) under the torque u, in place. */
void ${P}plant_step(double t, double *q, double *v, const double *u);

#endif

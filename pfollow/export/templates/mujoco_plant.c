
/* The true arm on MuJoCo (plant.physics: mujoco): the applied torque above (the command
 * after the limits, minus the disturbance, at the period's start), held over the period,
 * ${SUBSTEPS} mj_step of the model in ${MJB} (its integrator and timestep as configured).
 * MuJoCo's state lives in this file: one plant per process, for software-in-the-loop tests. */
#include <stdio.h>
#include <stdlib.h>
#include <math.h>
#include <mujoco/mujoco.h>

static mjModel *${P}mj_model = 0;
static mjData *${P}mj_data = 0;

void ${P}plant_step(double t, double *q, double *v, const double *u) {
    const double *arg[${SZ_ARG}];
    double *res[${SZ_RES}];
    long long iw[${SZ_IW}];
    double w[${SZ_W}], tau[${NV}];
    mjData *d;
    int i;
    if (!${P}mj_model) {
        ${P}mj_model = mj_loadModel("${MJB}", 0);
        if (!${P}mj_model) {
            fprintf(stderr, "cannot load the MuJoCo model ${MJB}\n");
            exit(6);
        }
        ${P}mj_data = mj_makeData(${P}mj_model);
    }
    d = ${P}mj_data;
    arg[0] = &t;
    arg[1] = q;
    arg[2] = v;
    arg[3] = u;
    res[0] = tau;
    ${FUNCTION}(arg, res, iw, w, 0);
${TO_QPOS}
    for (i = 0; i < ${NV}; ++i) {
        d->qvel[i] = v[i];
        d->qfrc_applied[i] = tau[i];
    }
    for (i = 0; i < ${SUBSTEPS}; ++i) mj_step(${P}mj_model, d);
${FROM_QPOS}
    for (i = 0; i < ${NV}; ++i) v[i] = d->qvel[i];
}

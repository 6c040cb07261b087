/* The export in closed loop with the simulated arm (${NAME}_plant.c: the compiled engine's
 * plant, or MuJoCo's). usage: closed_loop STEPS OUTPUT. From the configuration's q0 at rest,
 * STEPS periods of: the controller's sample, then the plant's period under its torque.
 * OUTPUT: STEPS rows of (t, q[NQ], v[NV], x[NX], u[NV], status), each before its step. */
#include <stdio.h>
#include <stdlib.h>

#include "${NAME}.h"
#include "${NAME}_plant.h"

#define WIDTH (1 + ${P}NQ + 2 * ${P}NV + ${P}NX + 1)

int main(int argc, char **argv) {
    FILE *out;
    double q[${P}NQ], v[${P}NV], row[WIDTH], t;
    long n, k;
    int j, p;
    ${P}controller c;
    ${P}output o;
    if (argc != 3) return 2;
    n = atol(argv[1]);
    out = fopen(argv[2], "wb");
    if (!out) return 3;
    ${P}init(&c);
    for (j = 0; j < ${P}NQ; ++j) q[j] = ${P}q0[j];
    for (j = 0; j < ${P}NV; ++j) v[j] = 0.0;
    for (k = 0; k < n; ++k) {
        t = k * c.period;
        p = 0;
        row[p++] = t;
        for (j = 0; j < ${P}NQ; ++j) row[p++] = q[j];
        for (j = 0; j < ${P}NV; ++j) row[p++] = v[j];
        for (j = 0; j < ${P}NX; ++j) row[p++] = c.x[j];
        ${P}step(&c, t, q, v, &o);
        for (j = 0; j < ${P}NV; ++j) row[p++] = o.u[j];
        row[p++] = (double) o.status;
        if (fwrite(row, sizeof(double), WIDTH, out) != WIDTH) return 4;
        ${P}plant_step(t, q, v, o.u);
    }
    return fclose(out) == 0 ? 0 : 5;
}

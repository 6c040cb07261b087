/* make bench: the cost of ${P}step per call on this machine. Calls it CALLS times along a
 * small motion from the configuration's initial state (q0 + 0.01 (sin(t + j) - sin j), v its
 * rate), each from the initial estimates, times every call with the monotonic clock and
 * prints the worst, the 99.9th percentile, the median and the mean. */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "${NAME}.h"

#define CALLS 20000

static double elapsed(const struct timespec *a, const struct timespec *b) {
    return (double) (b->tv_sec - a->tv_sec) + 1e-9 * (double) (b->tv_nsec - a->tv_nsec);
}

static int compare(const void *a, const void *b) {
    double x = *(const double *) a, y = *(const double *) b;
    return (x > y) - (x < y);
}

int main(void) {
    static double times[CALLS];
    ${P}controller c;
    ${P}output out;
    double q[${P}NQ], v[${P}NV], a0[${NX_ALLOC}], sum = 0.0, t;
    unsigned flagged = 0;
    int i, j;
    struct timespec a, b;
    ${P}init(&c);
    for (j = 0; j < ${P}NX; ++j) a0[j] = c.x[j];
    for (i = 0; i < CALLS; ++i) {
        /* this motion is no closed loop: the estimates would drift, so each call starts
         * from the initial ones */
        for (j = 0; j < ${P}NX; ++j) c.x[j] = a0[j];
        t = i * c.period;
        for (j = 0; j < ${P}NQ; ++j) q[j] = ${P}q0[j] + 0.01 * (sin(t + j) - sin((double) j));
        for (j = 0; j < ${P}NV; ++j) v[j] = 0.01 * cos(t + j);
        clock_gettime(CLOCK_MONOTONIC, &a);
        ${P}step(&c, t, q, v, &out);
        clock_gettime(CLOCK_MONOTONIC, &b);
        times[i] = elapsed(&a, &b);
        sum += times[i];
        flagged += out.status != 0;
    }
    qsort(times, CALLS, sizeof times[0], compare);
    printf("${P}step: %d calls, worst %.2f us, 99.9th percentile %.2f us, median %.2f us, "
           "mean %.2f us (%u with a status bit)\n", CALLS, 1e6 * times[CALLS - 1],
           1e6 * times[(int) (0.999 * CALLS)], 1e6 * times[CALLS / 2], 1e6 * sum / CALLS,
           flagged);
    return 0;
}

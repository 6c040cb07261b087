/* ${NAME}.h: the path-following controller "${DESCRIPTION}",
 * exported by pfollow ${VERSION} from ${CONFIG}.
 *
 * C99, no dependency beyond libm, no allocation, no global state: everything a controller
 * keeps lives in a ${P}controller that the caller owns, so several controllers can run at
 * once (re-entrant). See README.md beside this file for every input and output with units.
 */
#ifndef ${GUARD}
#define ${GUARD}

#ifdef __cplusplus
extern "C" {
#endif

#define ${P}NQ ${NQ}          /* joint positions */
#define ${P}NV ${NV}          /* joint velocities and torques */
#define ${P}NX ${NX}          /* the state: the estimates, then internal states */
#define ${P}NC ${NC}          /* constants: gains, limits, the model's parameters */
#define ${P}NT ${NT}          /* task dimension (3: position, 6: pose) */

/* status bits of one sample (0: healthy) */
${STATUS_DEFINES}
/* the bits that leave the state unchanged (see ${P}step) */
#define ${P}HOLDING ${HOLDING}u

typedef struct {
    double constants[${NC_ALLOC}]; /* the configuration's numbers, names in ${P}constant_names */
    double x[${NX_ALLOC}];         /* the state: estimates, then internal states; names in ${P}state_names */
    double s_hint;            /* the guess of the foot point's arc length for the next sample [m] */
    double period;            /* the control period [s], the state's integration step */
    long long iw[${SZ_IW}];       /* workspace of the generated code */
    double w[${SZ_W}];
} ${P}controller;

typedef struct {
    double u[${NV}];              /* the joint torques (forces) to apply [N m, N]; 0 when not finite */
    double x_rate[${NX_ALLOC}]; /* d x / dt: the estimates' (eq. 37), the internal states' */
    double s;                 /* the foot point's arc length [m] */
    double s_dot;             /* its rate [m/s] */
    double xi[3];             /* path coordinates (s, q2, q3) of the tool [m] */
    double xi_d[3];           /* their desired values (s_d(t), q2d, q3d) [m] */
    double task_error[${NT}];     /* xi - xi_d [m] (and, for a pose task, the orientation error [rad]) */
    unsigned status;          /* a sum of the status bits */
} ${P}output;

/* Fill *c with the configuration's values: constants, the initial state, the first
 * foot-point guess and the control period. Change any of them afterwards. */
void ${P}init(${P}controller *c);

/* One control sample at time t [s] (the timing law's clock, 0 at the start) and the measured
 * joint positions q[NQ] [rad, m] and velocities v[NV] [rad/s, m/s]. Writes *out; unless a
 * HOLDING bit is set, advances c->x by one period (explicit Euler of its rate).
 * Sets c->s_hint to s + s_dot period after a healthy sample, to the last Newton iterate s
 * when the projection did not converge (the next sample goes on from there), and leaves it
 * after a non-finite input. Returns out->status. */
unsigned ${P}step(${P}controller *c, double t, const double *q, const double *v, ${P}output *out);

/* What each status bit means, or "" for a bit that is not used. */
const char *${P}status_text(unsigned bit);

extern const char ${P}constant_names[${NC_ALLOC}][${NAME_SIZE}];
extern const char ${P}state_names[${NX_ALLOC}][${NAME_SIZE}];
extern const double ${P}q0[${NQ}]; /* the configuration's initial joint positions */

#ifdef __cplusplus
}
#endif

#endif


/* ------------------------------------------------------------------------------------------
 * The hand-written wrapper: ${P}init, ${P}step and the tables.
 * ---------------------------------------------------------------------------------------- */

static const double ${P}default_constants[${NC_ALLOC}] = {${CONSTANTS}};
static const double ${P}default_state[${NX_ALLOC}] = {${STATE}};
const double ${P}q0[${NQ}] = {${Q0}};
const char ${P}constant_names[${NC_ALLOC}][${NAME_SIZE}] = {${CONSTANT_NAMES}};
const char ${P}state_names[${NX_ALLOC}][${NAME_SIZE}] = {${STATE_NAMES}};

void ${P}init(${P}controller *c) {
    int i;
    for (i = 0; i < ${NC}; ++i) c->constants[i] = ${P}default_constants[i];
    for (i = 0; i < ${NX}; ++i) c->x[i] = ${P}default_state[i];
    c->s_hint = ${S_HINT};
    c->period = ${PERIOD};
}

unsigned ${P}step(${P}controller *c, double t, const double *q, const double *v, ${P}output *out) {
    const double *arg[${SZ_ARG}];
    double *res[${SZ_RES}];
    double a_next[${NX_ALLOC}], hint_next, status;
    int i;
    arg[0] = &t;
    arg[1] = q;
    arg[2] = v;
    arg[3] = c->x;
    arg[4] = &c->s_hint;
    arg[5] = c->constants;
    arg[6] = &c->period;
    res[0] = out->u;
    res[1] = a_next;
    res[2] = out->x_rate;
    res[3] = &hint_next;
    res[4] = &out->s;
    res[5] = &out->s_dot;
    res[6] = out->xi;
    res[7] = out->xi_d;
    res[8] = out->task_error;
    res[9] = &status;
    ${FUNCTION}(arg, res, c->iw, c->w, 0);
    for (i = 0; i < ${NX}; ++i) c->x[i] = a_next[i];
    c->s_hint = hint_next;
    out->status = (unsigned) status;
    return out->status;
}

const char *${P}status_text(unsigned bit) {
    switch (bit) {
${STATUS_CASES}
    default: return "";
    }
}

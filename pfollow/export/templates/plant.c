
void ${P}plant_step(double t, double *q, double *v, const double *u) {
    const double *arg[${SZ_ARG}];
    double *res[${SZ_RES}];
    long long iw[${SZ_IW}];
    double w[${SZ_W}], q_next[${NQ}], v_next[${NV}];
    int i;
    arg[0] = &t;
    arg[1] = q;
    arg[2] = v;
    arg[3] = u;
    res[0] = q_next;
    res[1] = v_next;
    ${FUNCTION}(arg, res, iw, w, 0);
    for (i = 0; i < ${NQ}; ++i) q[i] = q_next[i];
    for (i = 0; i < ${NV}; ++i) v[i] = v_next[i];
}

/* The export driven over recorded samples (pfollow export-c --check, and the tests).
 * usage: replay INPUT OUTPUT. INPUT: doubles n, mode, then n rows of (t, q[NQ], v[NV],
 * x[NX], s_hint). mode 0: every row sets the state and the foot-point guess; mode 1:
 * the first row does, then the controller carries them. OUTPUT: n rows of (u[NV],
 * x after the sample[NX], s, status). */
#include <stdio.h>
#include <stdlib.h>

#include "${NAME}.h"

#define IN_WIDTH (1 + ${P}NQ + ${P}NV + ${P}NX + 1)
#define OUT_WIDTH (${P}NV + ${P}NX + 2)

int main(int argc, char **argv) {
    FILE *in, *out;
    double head[2], row[IN_WIDTH], result[OUT_WIDTH];
    long n, k;
    int mode, j;
    ${P}controller c;
    ${P}output o;
    if (argc != 3) return 2;
    in = fopen(argv[1], "rb");
    out = fopen(argv[2], "wb");
    if (!in || !out || fread(head, sizeof(double), 2, in) != 2) return 3;
    n = (long) head[0];
    mode = (int) head[1];
    ${P}init(&c);
    for (k = 0; k < n; ++k) {
        if (fread(row, sizeof(double), IN_WIDTH, in) != IN_WIDTH) return 4;
        if (mode == 0 || k == 0) {
            for (j = 0; j < ${P}NX; ++j) c.x[j] = row[1 + ${P}NQ + ${P}NV + j];
            c.s_hint = row[IN_WIDTH - 1];
        }
        ${P}step(&c, row[0], row + 1, row + 1 + ${P}NQ, &o);
        for (j = 0; j < ${P}NV; ++j) result[j] = o.u[j];
        for (j = 0; j < ${P}NX; ++j) result[${P}NV + j] = c.x[j];
        result[OUT_WIDTH - 2] = o.s;
        result[OUT_WIDTH - 1] = (double) o.status;
        if (fwrite(result, sizeof(double), OUT_WIDTH, out) != OUT_WIDTH) return 5;
    }
    fclose(in);
    return fclose(out) == 0 ? 0 : 6;
}

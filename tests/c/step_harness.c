/*
 * tests/test_cross_target.py: the generated closed-loop step of one variant (AUVSIM_STEP, a function of
 * generated/auvsim_generated.c) applied STEPS times to each input set of a binary file, the resulting state
 * printed as the hex of its bits, one line per input set. The same file is compiled for the host and for
 * another target (aarch64, run under qemu-user); their outputs are compared byte for byte.
 *
 * File: int64 n, nx, nexo, np, nhold; then per set x (nx), exo at t, t + h/2, t + h (nexo each), p (np),
 * hold (nhold), h (1), float64.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "auvsim_generated.h"

#ifndef AUVSIM_STEP
#define AUVSIM_STEP auvsim_remedy_bio_step
#endif
#define CAT(a, b) a##b
#define XCAT(a, b) CAT(a, b)
#define STEPS 100

static int read_doubles(FILE *f, double *out, int64_t n) { return fread(out, sizeof(double), (size_t)n, f) == (size_t)n; }

int main(int argc, char **argv) {
    if (argc != 2) return 64;
    FILE *f = fopen(argv[1], "rb");
    int64_t head[5];
    if (!f || fread(head, sizeof(int64_t), 5, f) != 5) return 65;
    int64_t n = head[0], nx = head[1], nexo = head[2], np = head[3], nhold = head[4];
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    XCAT(AUVSIM_STEP, _work)(&sz_arg, &sz_res, &sz_iw, &sz_w);
    const casadi_real **arg = malloc(sizeof(*arg) * (size_t)(sz_arg > 7 ? sz_arg : 7));
    casadi_real **res = malloc(sizeof(*res) * (size_t)(sz_res > 2 ? sz_res : 2));
    casadi_int *iw = malloc(sizeof(*iw) * (size_t)(sz_iw + 1));
    casadi_real *w = malloc(sizeof(*w) * (size_t)(sz_w + 1));
    double *x = malloc(sizeof(double) * (size_t)nx), *x_next = malloc(sizeof(double) * (size_t)nx);
    double *exo = malloc(sizeof(double) * (size_t)(3 * nexo)), *p = malloc(sizeof(double) * (size_t)np);
    double *hold = malloc(sizeof(double) * (size_t)nhold), *aux = malloc(sizeof(double) * 4096), h;
    if (!arg || !res || !iw || !w || !x || !x_next || !exo || !p || !hold || !aux) return 66;
    for (int64_t i = 0; i < n; i++) {
        if (!read_doubles(f, x, nx) || !read_doubles(f, exo, 3 * nexo) || !read_doubles(f, p, np) ||
            !read_doubles(f, hold, nhold) || !read_doubles(f, &h, 1))
            return 67;
        for (int k = 0; k < STEPS; k++) {
            arg[0] = x; arg[1] = exo; arg[2] = exo + nexo; arg[3] = exo + 2 * nexo;
            arg[4] = p; arg[5] = hold; arg[6] = &h;
            res[0] = x_next; res[1] = aux;
            if (AUVSIM_STEP(arg, res, iw, w, 0)) return 68;
            memcpy(x, x_next, sizeof(double) * (size_t)nx);
        }
        for (int64_t j = 0; j < nx; j++) {
            uint64_t bits;
            memcpy(&bits, &x[j], sizeof bits);
            printf("%016llx%c", (unsigned long long)bits, j + 1 < nx ? ' ' : '\n');
        }
    }
    return 0;
}

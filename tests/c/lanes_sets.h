/*
 * The input sets of a step kernel and its lane version (tests/c/lanes_harness.c, benchmarks/lanes_timing.c):
 * the file of tests/test_lanes.py (int64 n_sets, a multiple of 4; int64 the sizes of the NIN inputs; then per
 * set the inputs, float64), the outputs' sizes, and the scalar kernel STEP with its work arrays.
 * Include after the kernels' headers, with STEP, NIN and NOUT defined.
 */
#ifndef AUVSIM_LANES_SETS_H
#define AUVSIM_LANES_SETS_H
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#define CAT(a, b) a##b
#define XCAT(a, b) CAT(a, b)

typedef struct {
    int64_t n, size[NIN], osize[NOUT], set_len, out_len;
    double *sets, *out;
    const casadi_real **arg;
    casadi_real **res;
    casadi_int *iw;
    casadi_real *w;
} lane_sets;

/* n vectors of 4 doubles, aligned as the vector type wants */
static double *vectors(int64_t n) {
    void *p = NULL;
    return posix_memalign(&p, 32, sizeof(double) * (size_t)(4 * n + 4)) ? NULL : p;
}

static int lane_sets_read(const char *path, lane_sets *s) {
    FILE *f = fopen(path, "rb");
    s->set_len = s->out_len = 0;
    if (!f || fread(&s->n, sizeof s->n, 1, f) != 1 || fread(s->size, sizeof(int64_t), NIN, f) != NIN || s->n % 4)
        return 0;
    for (int i = 0; i < NIN; i++) s->set_len += s->size[i];
    for (int o = 0; o < NOUT; o++) s->out_len += s->osize[o] = (int64_t)(XCAT(STEP, _sparsity_out)(o)[0]);
    size_t n_in = (size_t)(s->n * s->set_len), n_out = (size_t)(s->n * s->out_len);
    s->sets = malloc(sizeof(double) * n_in);
    s->out = malloc(sizeof(double) * n_out);
    if (!s->sets || !s->out || fread(s->sets, sizeof(double), n_in, f) != n_in) return 0;
    fclose(f);
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    XCAT(STEP, _work)(&sz_arg, &sz_res, &sz_iw, &sz_w);
    s->arg = malloc(sizeof(*s->arg) * (size_t)(sz_arg + NIN));
    s->res = malloc(sizeof(*s->res) * (size_t)(sz_res + NOUT));
    s->iw = malloc(sizeof(*s->iw) * (size_t)(sz_iw + 1));
    s->w = malloc(sizeof(*s->w) * (size_t)(sz_w + 1));
    return s->arg && s->res && s->iw && s->w;
}

/* the scalar kernel on set k, its outputs to s->out */
static int lane_sets_scalar(lane_sets *s, int64_t k) {
    const double *in = s->sets + k * s->set_len;
    for (int i = 0; i < NIN; i++) {
        s->arg[i] = in;
        in += s->size[i];
    }
    s->res[0] = s->out + k * s->out_len;
    for (int o = 1; o < NOUT; o++) s->res[o] = s->res[o - 1] + s->osize[o - 1];
    return STEP(s->arg, s->res, s->iw, s->w, 0);
}
#endif

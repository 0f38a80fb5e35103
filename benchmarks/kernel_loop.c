/*
 * Stand-alone timing harness for the generated RK4 step kernel (no Python).
 *
 * Compiled by benchmarks/run.py together with generated/auvsim_generated.c
 * under several compiler flag sets, to measure what the flags alone would
 * change in the extension's hot loop.  It runs the same loop as
 * rollout_loop() in auvsim/core/_core.c (the step kernel, or on a recorded step
 * the fused step_record kernel, and the event checks), without the GIL or
 * any Python.
 *
 * usage: kernel_loop INPUT.bin REPEATS MODE [VARIANT]
 *   INPUT.bin: int64 variant index, int64 n_steps, double h,
 *              double x0[NX], double p[NP], double exo[(2 n + 1) * NEXO]
 *   MODE 0: step only (nothing recorded);
 *        1: every step recorded by step_record (rollout_loop now);
 *        2: every step recorded by outputs, then step (rollout_loop before
 *           the fused kernel existed)
 *   VARIANT: index into the registry, overriding the one in INPUT.bin
 * prints:  <best ns/step> <median ns/step> x_final[0..NX-1] (%.17g)
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "auvsim_generated.h"
#include "auvsim_registry.h"

typedef int (*kernel_fn)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);
typedef int (*work_fn)(casadi_int *, casadi_int *, casadi_int *, casadi_int *);

#define ENTRY(v)                                                                      \
    {auvsim_##v##_step,        auvsim_##v##_step_work, auvsim_##v##_outputs, auvsim_##v##_outputs_work, \
     auvsim_##v##_step_record, auvsim_##v##_step_record_work},
static const struct {
    kernel_fn step;
    work_fn step_work;
    kernel_fn outputs;
    work_fn outputs_work;
    kernel_fn step_record;
    work_fn step_record_work;
} VARIANTS[] = {AUVSIM_VARIANTS(ENTRY)};

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv) {
    if (argc != 4 && argc != 5) {
        fprintf(stderr, "usage: %s INPUT.bin REPEATS MODE [VARIANT]\n", argv[0]);
        return 2;
    }
    FILE *f = fopen(argv[1], "rb");
    if (!f) return 2;
    int64_t vi, n;
    double h;
    if (fread(&vi, 8, 1, f) != 1 || fread(&n, 8, 1, f) != 1 || fread(&h, 8, 1, f) != 1) return 2;
    double x0[AUVSIM_NX], p[AUVSIM_NP];
    size_t nexo = (size_t)(2 * n + 1) * AUVSIM_NEXO;
    double *exo = malloc(sizeof(double) * nexo);
    if (fread(x0, 8, AUVSIM_NX, f) != AUVSIM_NX || fread(p, 8, AUVSIM_NP, f) != AUVSIM_NP ||
        fread(exo, 8, nexo, f) != nexo)
        return 2;
    fclose(f);
    int repeats = atoi(argv[2]), mode = atoi(argv[3]);
    if (argc == 5) vi = atoi(argv[4]);
    if (vi < 0 || vi >= (int64_t)(sizeof(VARIANTS) / sizeof(VARIANTS[0])) || mode < 0 || mode > 2) return 2;
    casadi_int sz_arg, sz_res, sz_iw, sz_w, a2, r2, i2, w2;
    VARIANTS[vi].step_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    for (int k = 0; k < 2; k++) {
        if (k == 0) VARIANTS[vi].outputs_work(&a2, &r2, &i2, &w2);
        else VARIANTS[vi].step_record_work(&a2, &r2, &i2, &w2);
        if (a2 > sz_arg) sz_arg = a2;
        if (r2 > sz_res) sz_res = r2;
        if (i2 > sz_iw) sz_iw = i2;
        if (w2 > sz_w) sz_w = w2;
    }
    const casadi_real **arg = malloc(sizeof(*arg) * (sz_arg + 1));
    casadi_real **res = malloc(sizeof(*res) * (sz_res + 1));
    casadi_int *iw = malloc(sizeof(*iw) * (sz_iw + 1));
    casadi_real *w = malloc(sizeof(*w) * (sz_w + 1));
    double *times = malloc(sizeof(double) * repeats);
    double x[AUVSIM_NX], x_next[AUVSIM_NX], aux[AUVSIM_NAUX], hold[AUVSIM_NHOLD] = {0};
    double y[AUVSIM_NY];
    double sink = 0.0;
    for (int rep = 0; rep < repeats; rep++) {
        memcpy(x, x0, sizeof x);
        double t0 = now();
        for (int64_t i = 0; i < n; i++) {
            const double *e0 = exo + (size_t)(2 * i) * AUVSIM_NEXO;
            if (mode == 2) {
                arg[0] = x; arg[1] = e0; arg[2] = p; arg[3] = hold;
                res[0] = y;
                VARIANTS[vi].outputs(arg, res, iw, w, 0);
                sink += y[0];
            }
            arg[0] = x; arg[1] = e0; arg[2] = e0 + AUVSIM_NEXO; arg[3] = e0 + 2 * AUVSIM_NEXO;
            arg[4] = p; arg[5] = hold; arg[6] = &h;
            res[0] = x_next; res[1] = aux;
            if (mode == 1) {
                res[2] = y;
                VARIANTS[vi].step_record(arg, res, iw, w, 0);
                sink += y[0];
            } else {
                VARIANTS[vi].step(arg, res, iw, w, 0);
            }
            /* the event checks of rollout_loop with the benchmark's settings
               (det_threshold 0, no sign-change check): only non-finite values */
            if (isnan(aux[AUVSIM_AUX_DET_INDEX])) return 3;
            for (int j = 0; j < AUVSIM_NX; j++)
                if (!isfinite(x_next[j])) return 3;
            memcpy(x, x_next, sizeof x);
        }
        times[rep] = (now() - t0) / (double)n * 1e9;
    }
    double best = times[0];
    for (int rep = 1; rep < repeats; rep++) best = times[rep] < best ? times[rep] : best;
    qsort(times, repeats, sizeof(double), cmp);
    printf("%.6g %.6g", best, times[repeats / 2]);
    for (int j = 0; j < AUVSIM_NX; j++) printf(" %.17g", x[j]);
    printf("\n");
    return sink == 12345.678 ? 1 : 0;
}

/* benchmarks/step_build.py's harness: every build of one step kernel timed in turn on the same inputs, and
 * compared bit for bit with the first (the extension's build). Prints JSON: {"ns": [[...] per build],
 * "differing": [count per build]}. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "step_build_table.h"

#define WORK (1 << 20)
#define STEPS 4000

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static unsigned long long state = 88172645463325252ULL;
static double uniform(void) { /* xorshift64: the same inputs in every run */
    state ^= state << 13; state ^= state >> 7; state ^= state << 17;
    return (double)(state >> 11) / 9007199254740992.0;
}

int main(int argc, char **argv) {
    int repeats = argc > 1 ? atoi(argv[1]) : 7;
    double *in[7], *w = malloc(WORK * sizeof(double)), out0[NBUILDS][NOUT0], out1[NBUILDS][NOUT1];
    long long *iw = malloc(WORK * sizeof(long long));
    const double *arg[64];
    double *res[64];
    for (int i = 0; i < 7; i++) {
        in[i] = malloc((size_t)SIZES[i] * sizeof(double) + 8);
        for (int j = 0; j < SIZES[i]; j++) in[i][j] = 0.1 + 0.5 * uniform();
        arg[i] = in[i];
    }
    in[5][0] = 0.0;  /* the hold flag off */
    in[6][0] = 0.01; /* h */
    printf("{\"ns\": [");
    double *ns = malloc(sizeof(double) * NBUILDS * (size_t)repeats);
    for (int r = 0; r < repeats; r++)
        for (int b = 0; b < NBUILDS; b++) {
            res[0] = out0[b]; res[1] = out1[b];
            double started = now();
            for (int k = 0; k < STEPS; k++) {
                BUILDS[b](arg, res, iw, w, 0);
                in[0][k % SIZES[0]] += 1e-12 * out0[b][0]; /* the next input depends on the output */
            }
            ns[b * repeats + r] = (now() - started) / STEPS * 1e9;
        }
    for (int b = 0; b < NBUILDS; b++) {
        printf("%s[", b ? ", " : "");
        for (int r = 0; r < repeats; r++) printf("%s%.1f", r ? ", " : "", ns[b * repeats + r]);
        printf("]");
    }
    printf("], \"differing\": [");
    int differing[NBUILDS] = {0};
    for (int k = 0; k < 2000; k++) {
        for (int i = 0; i < 5; i++)
            for (int j = 0; j < SIZES[i]; j++) in[i][j] = (uniform() - 0.5) * 4.0;
        for (int b = 0; b < NBUILDS; b++) {
            res[0] = out0[b]; res[1] = out1[b];
            BUILDS[b](arg, res, iw, w, 0);
            if (b && (memcmp(out0[b], out0[0], sizeof out0[0]) || memcmp(out1[b], out1[0], sizeof out1[0])))
                differing[b]++;
        }
    }
    for (int b = 0; b < NBUILDS; b++) printf("%s%d", b ? ", " : "", differing[b]);
    printf("]}\n");
    return 0;
}

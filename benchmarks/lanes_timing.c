/*
 * benchmarks/lanes.py: the time of one closed-loop RK4 step per run, CasADi's scalar kernel (STEP) against its lane
 * version (STEP_lanes_avx2: 4 runs per call; STEP_lanes_generic: two passes of 2), on the input sets of
 * tests/test_lanes.py's file format, the inputs already interleaved (what a batch loop keeps).
 *
 * usage: lanes_timing INPUT.bin REPEATS    prints per repeat: ns per run-step of scalar, avx2, generic
 */
#define _POSIX_C_SOURCE 200112L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "lanes_scalar.h"
#include "lanes_vector.h"

#define NIN 7
#define NOUT 2
#include "lanes_sets.h" /* tests/c/ */

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char **argv) {
    if (argc != 3) return 64;
    int repeats = atoi(argv[2]);
    lane_sets ls;
    if (!lane_sets_read(argv[1], &ls)) return 65;
    int64_t n = ls.n, *size = ls.size, *osize = ls.osize, set_len = ls.set_len;
    double *sets = ls.sets, *out = ls.out;
    int64_t groups = n / 4;
    double **in = malloc(sizeof(double *) * (size_t)(groups * NIN)), **rv = malloc(sizeof(double *) * (size_t)(groups * NOUT));
    for (int64_t g = 0; g < groups; g++) {
        for (int i = 0; i < NIN; i++) in[g * NIN + i] = vectors(size[i]);
        for (int o = 0; o < NOUT; o++) rv[g * NOUT + o] = vectors(osize[o]);
        for (int l = 0; l < 4; l++) {
            const double *s = sets + (g * 4 + l) * set_len;
            for (int i = 0; i < NIN; i++) {
                for (int64_t j = 0; j < size[i]; j++) in[g * NIN + i][4 * j + l] = s[j];
                s += size[i];
            }
        }
    }
    const int inner = 200;
    for (int r = 0; r < repeats; r++) {
        double t0 = now();
        for (int k = 0; k < inner; k++)
            for (int64_t m = 0; m < n; m++)
                if (lane_sets_scalar(&ls, m)) return 67;
        double scalar = now() - t0, times[2] = {0, 0};
        for (int b = 0; b < 2; b++) {
            if (b == 0 && !(AUVSIM_HAVE_AVX2 && __builtin_cpu_supports("avx2"))) continue;
            t0 = now();
            for (int k = 0; k < inner; k++)
                for (int64_t g = 0; g < groups; g++) {
                    const auvsim_lanes **a = (const auvsim_lanes **)(in + g * NIN);
                    auvsim_lanes **o = (auvsim_lanes **)(rv + g * NOUT);
#if AUVSIM_HAVE_AVX2
                    if (b == 0)
                        XCAT(STEP, _lanes_avx2)(a[0], a[1], a[2], a[3], a[4], a[5], a[6], o[0], o[1]);
                    else
#endif
                        XCAT(STEP, _lanes_generic)(a[0], a[1], a[2], a[3], a[4], a[5], a[6], o[0], o[1]);
                }
            times[b] = now() - t0;
        }
        double per = 1e9 / (double)(inner * n);
        printf("%.2f %.2f %.2f %.17g\n", scalar * per, times[0] * per, times[1] * per, out[0] + rv[0][0]);
    }
    return 0;
}

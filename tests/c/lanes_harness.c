/*
 * tests/test_lanes.py: one generated step kernel (STEP: CasADi's scalar C) against its lane version
 * (STEP_lanes_avx2 / _generic, derivation/lanes_c.py) on the same input sets, 4 sets per call of the lane
 * version. Writes the outputs of every set (x_next, aux) of the three to three files, float64.
 *
 * usage: lanes_harness INPUT.bin SCALAR.out AVX2.out GENERIC.out
 * INPUT.bin: int64 n_sets (a multiple of 4), int64 the sizes of the 7 inputs; then per set the 7 inputs.
 */
#define _POSIX_C_SOURCE 200112L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lanes_scalar.h"
#include "lanes_vector.h"

#define NIN 7
#define NOUT 2
#include "lanes_sets.h"

static int run_lanes(int avx2, int64_t n, const int64_t *size, const double *sets, int64_t set_len, int64_t *osize,
                     int64_t out_len, double *out) {
    double *in[NIN], *res[NOUT];
    for (int i = 0; i < NIN; i++)
        if (!(in[i] = vectors(size[i]))) return 1;
    for (int o = 0; o < NOUT; o++)
        if (!(res[o] = vectors(osize[o]))) return 1;
    for (int64_t g = 0; g < n / 4; g++) {
        for (int l = 0; l < 4; l++) {
            const double *s = sets + (g * 4 + l) * set_len;
            for (int i = 0; i < NIN; i++) {
                for (int64_t j = 0; j < size[i]; j++) in[i][4 * j + l] = s[j];
                s += size[i];
            }
        }
#if AUVSIM_HAVE_AVX2
        if (avx2 && __builtin_cpu_supports("avx2"))
            XCAT(STEP, _lanes_avx2)((const auvsim_lanes *)in[0], (const auvsim_lanes *)in[1], (const auvsim_lanes *)in[2],
                                    (const auvsim_lanes *)in[3], (const auvsim_lanes *)in[4], (const auvsim_lanes *)in[5],
                                    (const auvsim_lanes *)in[6], (auvsim_lanes *)res[0], (auvsim_lanes *)res[1]);
        else
#endif
            XCAT(STEP, _lanes_generic)((const auvsim_lanes *)in[0], (const auvsim_lanes *)in[1], (const auvsim_lanes *)in[2],
                                       (const auvsim_lanes *)in[3], (const auvsim_lanes *)in[4], (const auvsim_lanes *)in[5],
                                       (const auvsim_lanes *)in[6], (auvsim_lanes *)res[0], (auvsim_lanes *)res[1]);
        (void)avx2;
        for (int l = 0; l < 4; l++) {
            double *o = out + (g * 4 + l) * out_len;
            for (int r = 0; r < NOUT; r++) {
                for (int64_t j = 0; j < osize[r]; j++) o[j] = res[r][4 * j + l];
                o += osize[r];
            }
        }
    }
    for (int i = 0; i < NIN; i++) free(in[i]);
    for (int o = 0; o < NOUT; o++) free(res[o]);
    return 0;
}

int main(int argc, char **argv) {
    lane_sets s;
    if (argc != 5) return 64;
    if (!lane_sets_read(argv[1], &s)) return 65;
    for (int64_t k = 0; k < s.n; k++)
        if (lane_sets_scalar(&s, k)) return 67;
    size_t n_out = (size_t)(s.n * s.out_len);
    FILE *o = fopen(argv[2], "wb");
    fwrite(s.out, sizeof(double), n_out, o);
    fclose(o);
    for (int b = 0; b < 2; b++) {
        memset(s.out, 0, sizeof(double) * n_out);
        if (run_lanes(b == 0, s.n, s.size, s.sets, s.set_len, s.osize, s.out_len, s.out)) return 68;
        o = fopen(argv[3 + b], "wb");
        fwrite(s.out, sizeof(double), n_out, o);
        fclose(o);
    }
    return 0;
}

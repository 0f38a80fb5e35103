/*
 * benchmarks/export.py: the exported controller's step timed in C (auvsim export; docs/export.md §6).
 *
 * usage: export_timing INPUT.bin REPEATS
 *   INPUT.bin: the harness's input file (tests/c/export_harness.c), of a scenario without sensors.
 * Each repeat runs the whole horizon twice: the closed loop of <prefix>_controller_step and
 * <prefix>_plant_step (the controller sees the plant's state), then, on a fresh controller, the controller's
 * steps alone on the measurements and jets of that loop. Prints per repeat: ns per closed-loop step, ns per
 * controller step, and the final x (so that nothing is optimised away).
 */
#define _POSIX_C_SOURCE 199309L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "auvsim_controller.h"
#include "auvsim_plant.h"

#define NY AUVSIM_CONTROLLER_NY
#define NJET AUVSIM_CONTROLLER_NJET

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int read_ints(FILE *f, int64_t *out, size_t n) { return fread(out, sizeof(int64_t), n, f) == n; }

int main(int argc, char **argv) {
    if (argc != 3) return 64;
    FILE *f = fopen(argv[1], "rb");
    int repeats = atoi(argv[2]);
    int64_t head[8];
    if (!f || !read_ints(f, head, 8)) return 65;
    int64_t n = head[1], nx = head[3], nexo = head[4];
    int64_t xc_at[AUVSIM_CONTROLLER_NX], xp_at[AUVSIM_PLANT_NX], y_at[NY], w_at[AUVSIM_PLANT_NW], jet_at[NJET], skip[2 * NY + 3];
    if (!read_ints(f, xc_at, AUVSIM_CONTROLLER_NX) || !read_ints(f, xp_at, AUVSIM_PLANT_NX) || !read_ints(f, y_at, NY) ||
        !read_ints(f, w_at, AUVSIM_PLANT_NW) || !read_ints(f, jet_at, NJET) || !read_ints(f, skip, 2 * NY + 3))
        return 66;
    double *x0 = malloc(sizeof(double) * (size_t)nx), h;
    double *rows = malloc(sizeof(double) * (size_t)((2 * n + 1) * nexo));
    double *jets = malloc(sizeof(double) * (size_t)((2 * n + 1) * NJET)), *ws = malloc(sizeof(double) * (size_t)((2 * n + 1) * AUVSIM_PLANT_NW));
    double *ys = malloc(sizeof(double) * (size_t)(n * NY));
    if (!x0 || !rows || !jets || !ws || !ys || fread(x0, sizeof(double), (size_t)nx, f) != (size_t)nx ||
        fread(&h, sizeof(double), 1, f) != 1 || fread(rows, sizeof(double), (size_t)((2 * n + 1) * nexo), f) != (size_t)((2 * n + 1) * nexo))
        return 67;
    for (int64_t r = 0; r < 2 * n + 1; r++) {
        for (int j = 0; j < NJET; j++) jets[r * NJET + j] = rows[r * nexo + jet_at[j]];
        for (int j = 0; j < AUVSIM_PLANT_NW; j++) ws[r * AUVSIM_PLANT_NW + j] = rows[r * nexo + w_at[j]];
    }
    double xc0[AUVSIM_CONTROLLER_NX], xp0[AUVSIM_PLANT_NX], tau[3];
    for (int j = 0; j < AUVSIM_CONTROLLER_NX; j++) xc0[j] = x0[xc_at[j]];
    for (int j = 0; j < AUVSIM_PLANT_NX; j++) xp0[j] = x0[xp_at[j]];
    for (int k = 0; k < repeats; k++) {
        auvsim_controller c;
        auvsim_plant s;
        if (auvsim_controller_init(&c, NULL, xc0, h, 1) || auvsim_plant_init(&s, NULL, xp0, h)) return 68;
        double t0 = now();
        for (int64_t i = 0; i < n; i++) {
            double *y = ys + i * NY;
            for (int j = 0; j < NY; j++) y[j] = s.xp[j]; /* the plant state's first NY entries are what is seen */
            const double *jt = jets + 2 * i * NJET, *w = ws + 2 * i * AUVSIM_PLANT_NW;
            if (auvsim_controller_step(&c, y, jt, jt + NJET, jt + 2 * NJET, tau) ||
                auvsim_plant_step(&s, tau, w, w + AUVSIM_PLANT_NW, w + 2 * AUVSIM_PLANT_NW))
                return 69;
        }
        double loop = now() - t0;
        if (auvsim_controller_init(&c, NULL, xc0, h, 1)) return 68;
        t0 = now();
        for (int64_t i = 0; i < n; i++) {
            const double *jt = jets + 2 * i * NJET;
            if (auvsim_controller_step(&c, ys + i * NY, jt, jt + NJET, jt + 2 * NJET, tau)) return 69;
        }
        double alone = now() - t0;
        printf("%.3f %.3f %.17g %.17g\n", 1e9 * loop / (double)n, 1e9 * alone / (double)n, s.xp[0], c.xc[0]);
    }
    return 0;
}

/*
 * tests/test_export.py: the closed loop of an exported controller and its exported plant (auvsim export), driven
 * by the exogenous rows of a run, printing the loop's whole state at every record_every-th step. The test
 * compares it with auvsim.simulate's record, bit for bit.
 *
 * mode 0, the continuous-time controller: the harness integrates the controller's and the plant's states
 *   together by the simulation's RK4 formula, from the stage values of <prefix>_controller_output, _rates and
 *   <prefix>_plant_rates (the controller sees the held measurement where the sensors are on, else the plant's
 *   stage state; a held command where the command is sampled);
 * mode 1, the discrete controller as a vehicle runs it: <prefix>_controller_step on the held measurement, then
 *   <prefix>_plant_step with its command.
 * The sensors sample the state as the simulation's loop does (auvsim/core/_core.c): channel c every period[c]
 * steps, the state plus the error of the exogenous row, no sample where the error is NaN.
 *
 * With the navigation filter (navigated: mode 1 only) the samples and their fresh flags go to
 *   <prefix>_controller_step_sensed, and the controller reads the filter's estimate.
 *
 * Input file (int64 then float64): mode, n_steps, record_every, nx, nexo, hold_every, measuring, navigated, then the
 * positions (int64) of the controller's states in the loop's state (NX), of the plant's (NXP), of the seen
 * plant state (NY), of the plant's environment in the exogenous row (NW), of the jet (NJET), of the sensors'
 * errors (NY), the sensors' periods (NY) and the current (3); then x0 (nx), h, and the 2 n_steps + 1 exogenous
 * rows (nexo each). A fin allocation is told the current of each stage (<prefix>_controller_set_water).
 * Output file: float64 rows of nx, the state at steps 0, record_every, ... and after the last step.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "auvsim_controller.h"
#include "auvsim_plant.h"

#define NXC AUVSIM_CONTROLLER_NX
#define NY AUVSIM_CONTROLLER_NY
#define NJET AUVSIM_CONTROLLER_NJET
#define NXP AUVSIM_PLANT_NX
#define NW AUVSIM_PLANT_NW
#define NT AUVSIM_CONTROLLER_NTAU

typedef struct {
    int64_t xc[NXC > 0 ? NXC : 1], xp[NXP], y[NY], w[NW], jet[NJET], noise[NY], period[NY], current[3];
} positions;

static int read_ints(FILE *f, int64_t *out, size_t n) { return fread(out, sizeof(int64_t), n, f) == n; }
static int read_doubles(FILE *f, double *out, size_t n) { return fread(out, sizeof(double), n, f) == n; }

static void gather(const double *from, const int64_t *at, int n, double *to) {
    for (int j = 0; j < n; j++) to[j] = from[at[j]];
}

/* The rates of the loop's state at xs (full), written to k (full; only the two sides' entries). */
static int stage(auvsim_controller *c, auvsim_plant *s, const positions *ps, const double *xs, const double *e,
                 int measuring, const double *meas, int holding, const double *held, double *k) {
    double xc[NXC > 0 ? NXC : 1], xp[NXP], y[NY], jet[NJET], w[NW], tau[NT], xc_dot[NXC > 0 ? NXC : 1], xp_dot[NXP];
    gather(xs, ps->xc, NXC, xc);
    gather(xs, ps->xp, NXP, xp);
    gather(e, ps->jet, NJET, jet);
    gather(e, ps->w, NW, w);
    if (measuring) memcpy(y, meas, sizeof y);
    else gather(xs, ps->y, NY, y);
#if AUVSIM_CONTROLLER_FINS
    double water[3];
    gather(e, ps->current, 3, water);
    auvsim_controller_set_water(c, water);
#endif
    if (auvsim_controller_output(c, xc, y, jet, tau) || auvsim_controller_rates(c, xc, y, jet, xc_dot)) return 1;
    if (auvsim_plant_rates(s, xp, holding ? held : tau, w, xp_dot)) return 1;
    for (int j = 0; j < NXC; j++) k[ps->xc[j]] = xc_dot[j];
    for (int j = 0; j < NXP; j++) k[ps->xp[j]] = xp_dot[j];
    return 0;
}

int main(int argc, char **argv) {
    if (argc != 3) return 64;
    FILE *f = fopen(argv[1], "rb"), *out = fopen(argv[2], "wb");
    int64_t head[8];
    if (!f || !out || !read_ints(f, head, 8)) return 65;
    int64_t mode = head[0], n = head[1], every = head[2], nx = head[3], nexo = head[4], hold_every = head[5];
    int measuring = (int)head[6], navigated = (int)head[7];
    if (navigated && (mode != 1 || !AUVSIM_CONTROLLER_NAVIGATION)) return 73;
    positions ps;
    if (!read_ints(f, ps.xc, NXC) || !read_ints(f, ps.xp, NXP) || !read_ints(f, ps.y, NY) || !read_ints(f, ps.w, NW) ||
        !read_ints(f, ps.jet, NJET) || !read_ints(f, ps.noise, NY) || !read_ints(f, ps.period, NY) ||
        !read_ints(f, ps.current, 3))
        return 66;
    double *x = malloc(sizeof(double) * (size_t)nx), *xs = malloc(sizeof(double) * (size_t)nx), h;
    double *k[4], *rows = malloc(sizeof(double) * (size_t)((2 * n + 1) * nexo));
    for (int i = 0; i < 4; i++) k[i] = calloc((size_t)nx, sizeof(double));
    if (!x || !xs || !rows || !k[0] || !k[1] || !k[2] || !k[3]) return 67;
    if (!read_doubles(f, x, (size_t)nx) || !read_doubles(f, &h, 1) || !read_doubles(f, rows, (size_t)((2 * n + 1) * nexo)))
        return 68;
    auvsim_controller c;
    auvsim_plant s;
    double xc0[NXC > 0 ? NXC : 1], xp0[NXP], meas[NY], fresh[NY], held[NT], tau[NT];
    gather(x, ps.xc, NXC, xc0);
    gather(x, ps.xp, NXP, xp0);
    if (auvsim_controller_init(&c, NULL, xc0, h, hold_every > 0 ? (long)hold_every : 1) ||
        auvsim_plant_init(&s, NULL, xp0, h))
        return 69;
    memset(meas, 0, sizeof meas);
    const double h2 = h / 2, h6 = h / 6;
    for (int64_t i = 0;; i++) {
        if (i % every == 0 || i == n) fwrite(x, sizeof(double), (size_t)nx, out);
        if (i == n) break;
        const double *e[3] = {rows + (size_t)(2 * i) * (size_t)nexo, rows + (size_t)(2 * i + 1) * (size_t)nexo,
                              rows + (size_t)(2 * i + 2) * (size_t)nexo};
        if (measuring)
            for (int j = 0; j < NY; j++) {
                fresh[j] = ps.period[j] > 0 && i % ps.period[j] == 0 && !isnan(e[0][ps.noise[j]]);
                if (fresh[j] != 0.0) meas[j] = x[ps.y[j]] + e[0][ps.noise[j]];
            }
        if (mode == 1) {
            double jets[3][NJET], w[3][NW];
            for (int r = 0; r < 3; r++) {
                gather(e[r], ps.jet, NJET, jets[r]);
                gather(e[r], ps.w, NW, w[r]);
            }
            int status;
#if AUVSIM_CONTROLLER_NAVIGATION
            if (navigated) status = auvsim_controller_step_sensed(&c, meas, fresh, jets[0], jets[1], jets[2], tau);
            else
#endif
                status = auvsim_controller_step(&c, meas, jets[0], jets[1], jets[2], tau);
            if (status || auvsim_plant_step(&s, tau, w[0], w[1], w[2])) return 70;
            for (int j = 0; j < NXC; j++) x[ps.xc[j]] = c.xc[j];
            for (int j = 0; j < NXP; j++) x[ps.xp[j]] = s.xp[j];
            continue;
        }
        if (hold_every > 0 && i % hold_every == 0) { /* the command sampled at the step's start */
            double y[NY], jet[NJET];
            if (measuring) memcpy(y, meas, sizeof y);
            else gather(x, ps.y, NY, y);
            gather(x, ps.xc, NXC, c.xc);
            gather(e[0], ps.jet, NJET, jet);
            if (auvsim_controller_command(&c, y, jet, held)) return 71;
        }
        int holding = hold_every > 0;
        if (stage(&c, &s, &ps, x, e[0], measuring, meas, holding, held, k[0])) return 72;
        memcpy(xs, x, sizeof(double) * (size_t)nx);
        for (int j = 0; j < NXC; j++) xs[ps.xc[j]] = x[ps.xc[j]] + h2 * k[0][ps.xc[j]];
        for (int j = 0; j < NXP; j++) xs[ps.xp[j]] = x[ps.xp[j]] + h2 * k[0][ps.xp[j]];
        if (stage(&c, &s, &ps, xs, e[1], measuring, meas, holding, held, k[1])) return 72;
        for (int j = 0; j < NXC; j++) xs[ps.xc[j]] = x[ps.xc[j]] + h2 * k[1][ps.xc[j]];
        for (int j = 0; j < NXP; j++) xs[ps.xp[j]] = x[ps.xp[j]] + h2 * k[1][ps.xp[j]];
        if (stage(&c, &s, &ps, xs, e[1], measuring, meas, holding, held, k[2])) return 72;
        for (int j = 0; j < NXC; j++) xs[ps.xc[j]] = x[ps.xc[j]] + h * k[2][ps.xc[j]];
        for (int j = 0; j < NXP; j++) xs[ps.xp[j]] = x[ps.xp[j]] + h * k[2][ps.xp[j]];
        if (stage(&c, &s, &ps, xs, e[2], measuring, meas, holding, held, k[3])) return 72;
        for (int side = 0; side < 2; side++) {
            const int64_t *at = side ? ps.xp : ps.xc;
            for (int j = 0; j < (side ? NXP : NXC); j++) {
                int64_t m = at[j];
                x[m] = x[m] + h6 * (k[0][m] + 2 * k[1][m] + 2 * k[2][m] + k[3][m]);
            }
        }
    }
    fclose(out);
    return 0;
}

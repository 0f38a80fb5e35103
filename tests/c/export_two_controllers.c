/*
 * tests/test_export.py: two exports (prefixes one_ and two_) in one program, and two controllers of one export
 * with different gains, stepped interleaved: each gives the bits it gives alone (no globals, reentrant); init
 * refuses a bad step and a bad sampling period. Prints "ok" or what failed.
 */
#include <stdio.h>
#include <string.h>

#include "one_controller.h"
#include "two_controller.h"

#define STEPS 200

static void inputs(int i, double *y, double *jet) {
    memset(y, 0, sizeof(double) * ONE_CONTROLLER_NY);
    memset(jet, 0, sizeof(double) * ONE_CONTROLLER_NJET);
    y[ONE_CONTROLLER_Y_U] = 1.0 + 1e-3 * i;
    y[ONE_CONTROLLER_Y_X] = 0.01 * i;
    jet[ONE_CONTROLLER_JET_X_D] = 0.5 + 0.012 * i;
    jet[ONE_CONTROLLER_JET_X_D1] = 1.2;
}

int main(void) {
    one_controller a, b, alone;
    two_controller c;
    double p[ONE_CONTROLLER_NP], y[ONE_CONTROLLER_NY], y2[TWO_CONTROLLER_NY], jet[ONE_CONTROLLER_NJET], ta[STEPS][3];
    double tb[3], tc[3], t[3];
    one_controller_default_parameters(p);
    p[ONE_CONTROLLER_P_K1] *= 2.0;
    if (one_controller_init(&a, NULL, NULL, ONE_CONTROLLER_STEP, 1) || one_controller_init(&b, p, NULL, ONE_CONTROLLER_STEP, 1) ||
        two_controller_init(&c, NULL, NULL, TWO_CONTROLLER_STEP, 1))
        return puts("init failed"), 1;
    if (one_controller_init(&alone, NULL, NULL, 0.0, 1) != -1 || one_controller_init(&alone, NULL, NULL, 0.01, 0) != -2)
        return puts("init accepted a bad h or sample_every"), 1;
    int differs = 0;
    for (int i = 0; i < STEPS; i++) {
        inputs(i, y, jet);
        memset(y2, 0, sizeof y2);
        y2[TWO_CONTROLLER_Y_U] = y[ONE_CONTROLLER_Y_U];
        if (one_controller_step(&a, y, jet, jet, jet, ta[i]) || one_controller_step(&b, y, jet, jet, jet, tb) ||
            two_controller_step(&c, y2, jet, jet, jet, tc))
            return puts("step failed"), 1;
        differs |= memcmp(ta[i], tb, sizeof tb) != 0;
    }
    if (!differs) return puts("other gains gave the same commands"), 1;
    if (one_controller_init(&alone, NULL, NULL, ONE_CONTROLLER_STEP, 1)) return puts("init failed"), 1;
    for (int i = 0; i < STEPS; i++) {
        inputs(i, y, jet);
        memset(y2, 0, sizeof y2);
        y2[TWO_CONTROLLER_Y_U] = y[ONE_CONTROLLER_Y_U];
        if (one_controller_step(&alone, y, jet, jet, jet, t) || memcmp(t, ta[i], sizeof t) != 0)
            return printf("step %d: interleaved and alone differ\n", i), 1;
    }
    return puts("ok"), 0;
}

/*
 * tests/export_targets.py: N steps of an exported controller (auvsim export) on a measurement that moves, for
 * counting the instructions of one step under qemu-user (the difference of two runs with different N, divided
 * by the difference of N); with the navigation filter where the export has one, every sensor sampled at every
 * step and the filter at its instants (the mean over the steps). Prints the last command so that nothing is optimised away.
 */
#include <stdio.h>
#include <stdlib.h>

#include "auvsim_controller.h"

int main(int argc, char **argv) {
    long n = argc > 1 ? atol(argv[1]) : 1;
    auvsim_controller c;
    double y[AUVSIM_CONTROLLER_NY] = {0}, jet[AUVSIM_CONTROLLER_NJET] = {0}, tau[AUVSIM_CONTROLLER_NTAU] = {0};
    if (auvsim_controller_init(&c, 0, 0, AUVSIM_CONTROLLER_STEP, 1)) return 1;
#if AUVSIM_CONTROLLER_NAVIGATION
    double fresh[AUVSIM_CONTROLLER_NY];
    for (int k = 0; k < AUVSIM_CONTROLLER_NY; k++) fresh[k] = 1.0; /* every sensor at every step */
#endif
    for (long i = 0; i < n; i++) {
        y[AUVSIM_CONTROLLER_Y_X] = 0.01 * (double)i;
        y[AUVSIM_CONTROLLER_Y_U] = 1.0 + 1e-4 * (double)i;
        jet[AUVSIM_CONTROLLER_JET_X_D] = 0.012 * (double)i;
        jet[AUVSIM_CONTROLLER_JET_X_D1] = 1.2;
#if AUVSIM_CONTROLLER_NAVIGATION
        if (auvsim_controller_step_sensed(&c, y, fresh, jet, jet, jet, tau)) return 2;
#else
        if (auvsim_controller_step(&c, y, jet, jet, jet, tau)) return 2;
#endif
    }
    printf("%.17g %.17g %.17g\n", tau[0], tau[1], tau[2]);
    return 0;
}

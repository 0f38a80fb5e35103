/*
 * tests/export_targets.py: the smallest firmware that runs an exported controller (auvsim export), for its flash
 * and RAM on a Cortex-M: a controller in static memory stepped forever (with its navigation filter where the
 * export has one). With -DBASELINE the same firmware without
 * the controller; the difference of the two is what the controller costs.
 */
#include "auvsim_controller.h"

volatile double sink;
volatile int failed;

#ifndef BASELINE
static auvsim_controller controller;
#endif

int main(void) {
#ifndef BASELINE
    double y[AUVSIM_CONTROLLER_NY] = {0}, jet[AUVSIM_CONTROLLER_NJET] = {0}, tau[AUVSIM_CONTROLLER_NTAU];
    y[AUVSIM_CONTROLLER_Y_U] = 1.0;
    if (auvsim_controller_init(&controller, 0, 0, AUVSIM_CONTROLLER_STEP, AUVSIM_CONTROLLER_SAMPLE_EVERY)) failed = 1;
#if AUVSIM_CONTROLLER_NAVIGATION
    double fresh[AUVSIM_CONTROLLER_NY];
    for (int k = 0; k < AUVSIM_CONTROLLER_NY; k++) fresh[k] = 1.0;
#endif
    for (;;) {
#if AUVSIM_CONTROLLER_NAVIGATION
        if (auvsim_controller_step_sensed(&controller, y, fresh, jet, jet, jet, tau)) failed = 1;
#else
        if (auvsim_controller_step(&controller, y, jet, jet, jet, tau)) failed = 1;
#endif
        sink = tau[0];
    }
#else
    for (;;) sink = 1.0;
#endif
}

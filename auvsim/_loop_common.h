/*
 * What the two C loops share (auvsim/_core.c's rollout and auvsim/_sensitivity.c's sens_rollout):
 * the shape of a generated CasADi kernel, the float64 buffer check, the event codes, and the event
 * checks of one step with the order in which they apply.  Included by both extensions; every
 * function is static, so each extension has its own copy and nothing is exported.
 * Include after Python.h and a generated header that defines casadi_real and casadi_int.
 */
#ifndef AUVSIM_LOOP_COMMON_H
#define AUVSIM_LOOP_COMMON_H

#include <math.h>
#include <string.h>

typedef int (*kernel_fn)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);
typedef int (*work_fn)(casadi_int *, casadi_int *, casadi_int *, casadi_int *);
typedef const casadi_int *(*sparsity_fn)(casadi_int);
typedef casadi_int (*count_fn)(void);

/* One generated function: its evaluation, work sizes and sparsities. */
typedef struct {
    kernel_fn eval;
    work_fn work;
    sparsity_fn sparsity_in, sparsity_out;
    count_fn n_in, n_out;
} kernel;

#define KERNEL(v, kind)                                                              \
    {auvsim_##v##_##kind, auvsim_##v##_##kind##_work, auvsim_##v##_##kind##_sparsity_in, \
     auvsim_##v##_##kind##_sparsity_out, auvsim_##v##_##kind##_n_in, auvsim_##v##_##kind##_n_out}

/* Event codes; the Python side names and words them (auvsim.events). */
enum { EV_NONE = 0, EV_NONFINITE = 1, EV_THETA = 2, EV_DET = 3, EV_DIVERGED = 4 };

/* What ends a run, with the positions it looks at (from the manifest). */
typedef struct {
    Py_ssize_t theta_index, det_index;
    double theta_limit, theta_domain, det_threshold;
    int det_sign_change;
} checks;

/* Zero-order hold of the applied input (every = 0: none). */
typedef struct {
    Py_ssize_t every, flag_index, tau_start, applied_start, ntau;
} sampling;

/* One writable or read-only C-contiguous float64 buffer of at least `need` doubles. */
static int get_doubles(PyObject *obj, Py_buffer *view, int writable, Py_ssize_t need, const char *what) {
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) != 0) {
        PyErr_Format(PyExc_TypeError, "%s: expected a %sC-contiguous float64 buffer", what,
                     writable ? "writable " : "");
        return 0;
    }
    if (view->itemsize != sizeof(double) || view->format == NULL || strcmp(view->format, "d") != 0) {
        PyErr_Format(PyExc_TypeError, "%s: expected float64 items (format 'd')", what);
        PyBuffer_Release(view);
        return 0;
    }
    if (view->len / (Py_ssize_t)sizeof(double) < need) {
        PyErr_Format(PyExc_ValueError, "%s: needs at least %zd doubles, got %zd", what, need,
                     view->len / (Py_ssize_t)sizeof(double));
        PyBuffer_Release(view);
        return 0;
    }
    return 1;
}

/*
 * The checks that reject a computed step (x_next of n entries, det = det(I - G) of the step), in
 * their order: a non-finite det(I - G); abs(det) < det_threshold or (if det_sign_change) a sign
 * change from *det_prev (*det_prev then takes det); a non-finite state; abs(theta) >= theta_domain
 * (the step diverged).  Returns EV_NONE for an accepted step, and then sets *det_prev = det.
 */
static int rejected_step(const checks *ck, double det, double *det_prev, const double *x_next, Py_ssize_t n) {
    if (isnan(det)) return EV_NONFINITE;
    if (fabs(det) < ck->det_threshold || (ck->det_sign_change && (*det_prev) * det < 0.0)) {
        *det_prev = det;
        return EV_DET;
    }
    for (Py_ssize_t j = 0; j < n; j++)
        if (!isfinite(x_next[j])) return EV_NONFINITE;
    if (fabs(x_next[ck->theta_index]) >= ck->theta_domain) return EV_DIVERGED;
    *det_prev = det;
    return EV_NONE;
}

/* The check of an accepted state: abs(theta) >= theta_limit ends the run with the state kept. */
static int theta_limit_reached(const checks *ck, const double *x) {
    return fabs(x[ck->theta_index]) >= ck->theta_limit;
}

#endif

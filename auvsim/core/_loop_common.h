/*
 * What the C loops share (auvsim/core/_core.c's rollout, its lanes' loop and auvsim/tune/_sensitivity.c's
 * loops): the shape of a generated CasADi kernel, the float64 buffers of a call (one set, released at
 * once), the loop settings read by name (generated/auvsim_loop.h), the exogenous rows of a chunk, the
 * sensors' samples, the event codes, and the event checks of one step with the order in which they apply,
 * and the switch between the builds of the vector kernels.  Included by
 * both extensions; every function is static, so each extension has its own copy and nothing is
 * exported.  Include after Python.h and a generated header that defines casadi_real and casadi_int.
 */
#ifndef AUVSIM_LOOP_COMMON_H
#define AUVSIM_LOOP_COMMON_H

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "auvsim_loop.h"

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

/* Event codes; the Python side names and words them (auvsim.core.events). */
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

/* Sensors: channel c (plant state state_start + c) is sampled every periods[c] steps
 * (0: never) into hold[meas_start + c], with the error exo[noise_start + c] of that step. */
typedef struct {
    const double *periods;
    Py_ssize_t n_channels, meas_start, state_start, noise_start;
} sensors;

/* The navigation filter in the loop (docs/navigation.md §5; filter 0: off): kernel filter - 1 of the
 * extension's filters runs every `every` steps; the sensors' samples go to nav[raw_start + c] instead of
 * the hold, and nav[record_start .. + record_size) is what a recorded row keeps; after every accepted step
 * the step-auxiliary channel force_index (the applied surge force) is added to nav[force_start] and the
 * steps are counted in nav[force_start + 1], which the filter reads and clears. */
typedef struct {
    Py_ssize_t filter, every, raw_start, record_start, record_size, force_index, force_start;
} navigation;

/* The loop settings of a run (derivation/layout.py LOOP, read by position: generated/auvsim_loop.h). */
typedef struct {
    double h;
    checks ck;
    sampling sm;
    sensors se;
    navigation nv;
} loop_settings;

/* The sizes a loop's settings are checked against. */
typedef struct {
    Py_ssize_t nx, nexo, nhold, naux, ncontrol;
} loop_bounds;

/*
 * A private, cache-line aligned copy of a small buffer that a loop writes at every step (the
 * state, the hold, det_prev).  Python may allocate the buffers of several callers side by side
 * (the direction groups of a sensitivity run); written at every step from two threads, a shared
 * cache line would bounce between the cores.  private_open copies in, private_close copies back
 * and frees.
 */
typedef struct {
    double *caller, *local;
    void *block;
    Py_ssize_t n;
} private_copy;

/* Private copies of the n buffers callers[i] of sizes[i] doubles (pc[i].local); 0 (all freed,
 * MemoryError set) when memory runs out. */
static int private_open(private_copy *pc, int n, double *const callers[], const Py_ssize_t sizes[]) {
    for (int i = 0; i < n; i++) {
        pc[i].caller = callers[i];
        pc[i].n = sizes[i];
        pc[i].block = malloc(sizeof(double) * (size_t)(sizes[i] + 16));
        if (!pc[i].block) {
            while (i-- > 0) free(pc[i].block);
            PyErr_NoMemory();
            return 0;
        }
        pc[i].local = (double *)(((uintptr_t)pc[i].block + 63) & ~(uintptr_t)63);
        memcpy(pc[i].local, callers[i], sizeof(double) * (size_t)sizes[i]);
    }
    return 1;
}

/* Copy the n private copies back to their callers and free them (no Python call: GIL not needed). */
static void private_close(private_copy *pc, int n) {
    for (int i = 0; i < n; i++) {
        memcpy(pc[i].caller, pc[i].local, sizeof(double) * (size_t)pc[i].n);
        free(pc[i].block);
    }
}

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

/* Every buffer of one call, released together (no chain of labels on the error paths). */
enum { MAX_VIEWS = 24 };
typedef struct {
    Py_buffer view[MAX_VIEWS];
    int n;
} buffer_set;

/* The float64 data of `obj` (at least `need` doubles; writable if asked), kept in the set; NULL with an
 * exception set on failure. */
static double *buffer_get(buffer_set *bs, PyObject *obj, int writable, Py_ssize_t need, const char *what) {
    if (bs->n >= MAX_VIEWS) {
        PyErr_SetString(PyExc_RuntimeError, "too many buffers in one call");
        return NULL;
    }
    if (!get_doubles(obj, &bs->view[bs->n], writable, need, what)) return NULL;
    return (double *)bs->view[bs->n++].buf;
}

/* The number of doubles of the buffer last taken into the set. */
static Py_ssize_t buffer_last_len(const buffer_set *bs) { return bs->view[bs->n - 1].len / (Py_ssize_t)sizeof(double); }

static void buffer_set_release(buffer_set *bs) {
    while (bs->n > 0) PyBuffer_Release(&bs->view[--bs->n]);
}

/* An integer argument (an int, or anything with __index__, such as a NumPy integer), named in its error. */
static int index_argument(PyObject *obj, const char *name, Py_ssize_t *out) {
    Py_ssize_t v = PyNumber_AsSsize_t(obj, PyExc_OverflowError);
    if (v == -1 && PyErr_Occurred()) {
        if (PyErr_ExceptionMatches(PyExc_TypeError)) {
            PyErr_Clear();
            PyErr_Format(PyExc_TypeError, "%s: expected an integer, got %.100s", name, Py_TYPE(obj)->tp_name);
        }
        return 0;
    }
    *out = v;
    return 1;
}

/* An optional keyword argument given as None is absent. */
static PyObject *absent_if_none(PyObject *obj) { return obj == Py_None ? NULL : obj; }

/* n_steps steps of rows of `width` doubles (2 n_steps + 1 rows, or n_steps kept rows) count within a
 * Py_ssize_t: the buffer checks multiply them. */
static int steps_fit(Py_ssize_t n_steps, Py_ssize_t width, const char *function) {
    Py_ssize_t limit = PY_SSIZE_T_MAX / 4 / (width > 0 ? width : 1);
    if (n_steps > limit) {
        PyErr_Format(PyExc_ValueError, "%s: n_steps = %zd is too many steps for rows of %zd doubles (at most %zd)",
                     function, n_steps, width, limit);
        return 0;
    }
    return 1;
}

/* Keyword arguments that must be given: a TypeError naming the first one that is not. */
static int required(const char *function, int n, PyObject *const values[], const char *const names[]) {
    for (int i = 0; i < n; i++)
        if (values[i] == NULL) {
            PyErr_Format(PyExc_TypeError, "%s() missing required keyword argument '%s'", function, names[i]);
            return 0;
        }
    return 1;
}

/* A position stored in the settings: a whole number in [lo, hi]. */
static int settings_index(const double *s, int at, Py_ssize_t lo, Py_ssize_t hi, Py_ssize_t *out, const char *name) {
    double v = s[at];
    if (!(v >= (double)lo && v <= (double)hi) || v != floor(v)) {
        PyErr_Format(PyExc_IndexError, "loop settings: %s must be a whole number from %zd to %zd", name, lo, hi);
        return 0;
    }
    *out = (Py_ssize_t)v;
    return 1;
}

/* The loop settings (a float64 buffer in the layout LOOP), each position checked against its vector. */
static int settings_read(buffer_set *bs, PyObject *obj, const loop_bounds *b, loop_settings *out) {
    const double *s = buffer_get(bs, obj, 0, AUVSIM_LOOP_FIXED, "settings");
    if (!s) return 0;
    Py_ssize_t n = buffer_last_len(bs), ntau, n_sensors;
    out->h = s[AUVSIM_LOOP_H];
    out->ck.theta_limit = s[AUVSIM_LOOP_THETA_LIMIT];
    out->ck.theta_domain = s[AUVSIM_LOOP_THETA_DOMAIN];
    out->ck.det_threshold = s[AUVSIM_LOOP_DET_THRESHOLD];
    out->ck.det_sign_change = s[AUVSIM_LOOP_DET_SIGN_CHANGE] != 0.0;
    if (!settings_index(s, AUVSIM_LOOP_THETA_INDEX, 0, b->nx - 1, &out->ck.theta_index, "theta_index") ||
        !settings_index(s, AUVSIM_LOOP_DET_INDEX, 0, b->naux - 1, &out->ck.det_index, "det_index") ||
        !settings_index(s, AUVSIM_LOOP_HOLD_EVERY, 0, PY_SSIZE_T_MAX / 2, &out->sm.every, "hold_every") ||
        !settings_index(s, AUVSIM_LOOP_HOLD_FLAG_INDEX, 0, b->nhold - 1, &out->sm.flag_index, "hold_flag_index") ||
        !settings_index(s, AUVSIM_LOOP_N_TAU, 0, b->nhold, &ntau, "n_tau") ||
        !settings_index(s, AUVSIM_LOOP_HOLD_TAU_START, 0, b->nhold - ntau, &out->sm.tau_start, "hold_tau_start") ||
        !settings_index(s, AUVSIM_LOOP_CONTROL_TAU_HOLD_START, 0, b->ncontrol - ntau, &out->sm.applied_start,
                        "control_tau_hold_start") ||
        !settings_index(s, AUVSIM_LOOP_N_SENSORS, 0, n - AUVSIM_LOOP_FIXED, &n_sensors, "n_sensors"))
        return 0;
    out->sm.ntau = ntau;
    out->se.n_channels = n_sensors;
    out->se.periods = s + AUVSIM_LOOP_SENSOR_PERIOD;
    out->se.meas_start = out->se.state_start = out->se.noise_start = 0;
    if (n_sensors > 0 &&
        (!settings_index(s, AUVSIM_LOOP_SENSOR_HOLD_START, 0, b->nhold - n_sensors, &out->se.meas_start,
                         "sensor_hold_start") ||
         !settings_index(s, AUVSIM_LOOP_SENSOR_STATE_START, 0, b->nx - n_sensors, &out->se.state_start,
                         "sensor_state_start") ||
         !settings_index(s, AUVSIM_LOOP_SENSOR_NOISE_START, 0, b->nexo - n_sensors, &out->se.noise_start,
                         "sensor_noise_start")))
        return 0;
    navigation *nv = &out->nv;
    if (!settings_index(s, AUVSIM_LOOP_NAVIGATION_FILTER, 0, 1 << 20, &nv->filter, "navigation_filter") ||
        !settings_index(s, AUVSIM_LOOP_NAVIGATION_EVERY, 0, PY_SSIZE_T_MAX / 2, &nv->every, "navigation_every") ||
        !settings_index(s, AUVSIM_LOOP_NAVIGATION_RAW_START, 0, PY_SSIZE_T_MAX / 2, &nv->raw_start,
                        "navigation_raw_start") ||
        !settings_index(s, AUVSIM_LOOP_NAVIGATION_RECORD_START, 0, PY_SSIZE_T_MAX / 2, &nv->record_start,
                        "navigation_record_start") ||
        !settings_index(s, AUVSIM_LOOP_NAVIGATION_RECORD_SIZE, 0, PY_SSIZE_T_MAX / 2, &nv->record_size,
                        "navigation_record_size") ||
        !settings_index(s, AUVSIM_LOOP_NAVIGATION_FORCE_INDEX, 0, b->naux - 1, &nv->force_index,
                        "navigation_force_index") ||
        !settings_index(s, AUVSIM_LOOP_NAVIGATION_FORCE_START, 0, PY_SSIZE_T_MAX / 2, &nv->force_start,
                        "navigation_force_start"))
        return 0;
    if (nv->filter > 0 && (nv->every < 1 || n_sensors == 0)) {
        PyErr_SetString(PyExc_ValueError, "loop settings: a navigation filter needs navigation_every >= 1 and sensors");
        return 0;
    }
    for (Py_ssize_t c = 0; c < n_sensors; c++) {
        double period = out->se.periods[c];
        if (!(period >= 0.0 && period <= (double)(PY_SSIZE_T_MAX / 2)) || period != floor(period)) {
            PyErr_Format(PyExc_ValueError, "loop settings: sensor period %zd must be a whole number >= 0", c);
            return 0;
        }
    }
    return 1;
}

/*
 * The exogenous rows of a chunk of n steps (rows 0 .. 2n at the half steps), in one of two forms (the
 * keyword arguments of a loop, auvsim.core.exogenous.ExoChunk.arguments):
 *  - rows: 2n+1 full rows of nexo doubles;
 *  - jet, env, env_constant: the first njet columns of every row from `jet` ((2n+1) x njet: a reference
 *    jet that many runs share, read in place), the other nexo - njet columns from `env` (2n+1 rows, or a
 *    single row for every time if env_constant); blend_weights and blend_offset add the shaped start to
 *    the jet of the first nb rows: the weights are nb x L, the offset has m entries, and column k m + j
 *    of row r gets weights[r][k] * offset[j] (auvsim.signals.references.add_blend_rows, the same products
 *    and sums).
 * exo_stage() gives the three stage rows of step i; split rows are assembled into three scratch
 * rows, and a step that follows the previous one reuses its last row as its first.
 */
typedef struct {
    const double *full, *jet, *env, *weights, *offset;
    int split, env_constant;
    Py_ssize_t nexo, njet;
    Py_ssize_t blend_rows, blend_levels, blend_width; /* nb, L, m (blend_rows 0: no blend) */
    Py_ssize_t staged; /* the step whose rows the scratch holds (-2: none) */
    double *scratch;   /* 3 * nexo */
    double *rows[3];
} exo_rows;

static void exo_close(exo_rows *ex) {
    free(ex->scratch);
    ex->scratch = NULL;
}

/* The blend of a split chunk: weights (nb x L, nb <= n_rows) and offset (m), with L m <= njet. */
static int exo_open_blend(buffer_set *bs, exo_rows *ex, PyObject *oweights, PyObject *ooffset, Py_ssize_t n_rows) {
    if (!(ex->offset = buffer_get(bs, ooffset, 0, 1, "blend_offset"))) return 0;
    ex->blend_width = buffer_last_len(bs);
    if (!(ex->weights = buffer_get(bs, oweights, 0, 0, "blend_weights"))) return 0;
    const Py_buffer *w = &bs->view[bs->n - 1];
    if (w->ndim != 2) {
        PyErr_SetString(PyExc_ValueError, "blend_weights: expected rows x levels (2 dimensions)");
        return 0;
    }
    ex->blend_rows = w->shape[0];
    ex->blend_levels = w->shape[1];
    if (ex->blend_rows > n_rows || ex->blend_levels * ex->blend_width > ex->njet) {
        PyErr_Format(PyExc_ValueError, "exo blend: %zd rows of %zd levels x %zd do not fit %zd rows of %zd jet columns",
                     ex->blend_rows, ex->blend_levels, ex->blend_width, n_rows, ex->njet);
        return 0;
    }
    return 1;
}

/* The rows of a chunk from the keyword arguments rows, or jet, env, env_constant (and blend_weights,
 * blend_offset); the buffers go into `bs`, and the caller calls exo_close after releasing them. */
static int exo_open(buffer_set *bs, exo_rows *ex, PyObject *orows, PyObject *ojet, PyObject *oenv, int env_constant,
                    PyObject *oweights, PyObject *ooffset, Py_ssize_t n_steps, Py_ssize_t nexo) {
    Py_ssize_t n_rows = 2 * n_steps + 1;
    memset(ex, 0, sizeof(*ex));
    ex->nexo = nexo;
    ex->staged = -2;
    orows = absent_if_none(orows);
    ojet = absent_if_none(ojet);
    oenv = absent_if_none(oenv);
    oweights = absent_if_none(oweights);
    ooffset = absent_if_none(ooffset);
    if (!steps_fit(n_steps, nexo, "exogenous rows")) return 0;
    if ((orows != NULL) == (ojet != NULL) || (ojet != NULL) != (oenv != NULL) || (oweights != NULL) != (ooffset != NULL) ||
        (orows != NULL && oweights != NULL)) {
        PyErr_SetString(PyExc_TypeError, "the exogenous rows are rows=, or jet= and env= (with blend_weights= and "
                                         "blend_offset= together)");
        return 0;
    }
    if (orows) return (ex->full = buffer_get(bs, orows, 0, n_rows * nexo, "rows")) != NULL;
    ex->split = 1;
    ex->env_constant = env_constant;
    if (!(ex->jet = buffer_get(bs, ojet, 0, 0, "jet"))) return 0;
    const Py_buffer *j = &bs->view[bs->n - 1];
    ex->njet = j->ndim == 2 ? j->shape[1] : 0;
    if (ex->njet < 1 || ex->njet > nexo || j->shape[0] < n_rows) {
        PyErr_Format(PyExc_ValueError, "jet: expected at least %zd rows of 1 to %zd columns", n_rows, nexo);
        return 0;
    }
    Py_ssize_t nenv = nexo - ex->njet;
    if (!(ex->env = buffer_get(bs, oenv, 0, (env_constant ? 1 : n_rows) * nenv, "env"))) return 0;
    if (oweights && !exo_open_blend(bs, ex, oweights, ooffset, n_rows)) return 0;
    ex->scratch = malloc(sizeof(double) * (size_t)(3 * nexo + 1));
    if (!ex->scratch) {
        PyErr_NoMemory();
        return 0;
    }
    for (int k = 0; k < 3; k++) {
        ex->rows[k] = ex->scratch + (size_t)k * (size_t)nexo;
        if (env_constant) memcpy(ex->rows[k] + ex->njet, ex->env, sizeof(double) * (size_t)nenv);
    }
    return 1;
}

static void exo_fill(const exo_rows *ex, Py_ssize_t row, double *dst) {
    Py_ssize_t nenv = ex->nexo - ex->njet;
    memcpy(dst, ex->jet + (size_t)row * (size_t)ex->njet, sizeof(double) * (size_t)ex->njet);
    if (row < ex->blend_rows) {
        const double *w = ex->weights + (size_t)row * (size_t)ex->blend_levels;
        for (Py_ssize_t k = 0; k < ex->blend_levels; k++)
            for (Py_ssize_t j = 0; j < ex->blend_width; j++) {
                double product = w[k] * ex->offset[j];
                dst[k * ex->blend_width + j] += product;
            }
    }
    if (!ex->env_constant)
        memcpy(dst + ex->njet, ex->env + (size_t)row * (size_t)nenv, sizeof(double) * (size_t)nenv);
}

/* The rows of step i at t_i, t_i + h/2, t_i + h. */
static void exo_stage(exo_rows *ex, Py_ssize_t i, const double *e[3]) {
    if (!ex->split) {
        const double *base = ex->full + (size_t)(2 * i) * (size_t)ex->nexo;
        for (int k = 0; k < 3; k++) e[k] = base + (size_t)k * (size_t)ex->nexo;
        return;
    }
    if (i == ex->staged + 1) {
        double *last = ex->rows[2];
        ex->rows[2] = ex->rows[0];
        ex->rows[0] = last;
        exo_fill(ex, 2 * i + 1, ex->rows[1]);
        exo_fill(ex, 2 * i + 2, ex->rows[2]);
    } else {
        for (int k = 0; k < 3; k++) exo_fill(ex, 2 * i + k, ex->rows[k]);
    }
    ex->staged = i;
    for (int k = 0; k < 3; k++) e[k] = ex->rows[k];
}

/* The sensors' samples of the step at `global` (exogenous row e0): channel c, where due, takes the plant state
 * plus its error into samples[c]; fresh[c] (if fresh) says whether it did. */
static void sample_sensors(const sensors *se, Py_ssize_t global, const double *e0, const double *x, double *samples,
                           double *fresh) {
    for (Py_ssize_t c = 0; c < se->n_channels; c++) {
        Py_ssize_t period = (Py_ssize_t)se->periods[c];
        /* a NaN sensor error is a sample the sensor does not give (an outage: [sensors] <group>_outages) */
        int due = period > 0 && global % period == 0 && !isnan(e0[se->noise_start + c]);
        if (due) samples[c] = x[se->state_start + c] + e0[se->noise_start + c];
        if (fresh) fresh[c] = due ? 1.0 : 0.0;
    }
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

static Py_ssize_t sparsity_numel(const casadi_int *sp) { return (Py_ssize_t)(sp[0] * sp[1]); }

/* Whether this CPU runs the AVX2 builds of the vector kernels (the tangent kernels, the lanes steps), which the
 * generated headers compile where the compiler targets x86-64 (AUVSIM_HAVE_AVX2). */
#ifndef AUVSIM_HAVE_AVX2
#define AUVSIM_HAVE_AVX2 0
#endif
static int cpu_has_avx2(void) {
#if AUVSIM_HAVE_AVX2
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") ? 1 : 0;
#else
    return 0;
#endif
}

/* The `build=None` call of a vector kernel family's build switch (tangent_build, lanes_build): the build in use
 * (*use_avx2: 1 AVX2, 0 the baseline) as "avx2" or "generic"; with an argument, choose it and return the previous
 * one.  `what` names the kernels in the error. */
static PyObject *choose_build(PyObject *args, int *use_avx2, const char *what) {
    const char *build = NULL;
    if (!PyArg_ParseTuple(args, "|z", &build)) return NULL;
    PyObject *previous = PyUnicode_FromString(*use_avx2 ? "avx2" : "generic");
    if (!previous || !build) return previous;
    if (strcmp(build, "generic") == 0) *use_avx2 = 0;
    else if (strcmp(build, "avx2") == 0 && cpu_has_avx2()) *use_avx2 = 1;
    else {
        Py_DECREF(previous);
        PyErr_Format(PyExc_ValueError, "%s build %s is not available here (generic%s)", what, build,
                     cpu_has_avx2() ? ", avx2" : "");
        return NULL;
    }
    return previous;
}

/* Call one generated kernel once on Python buffers (the `evaluate` of both extensions): inputs
 * and outputs are sequences of float64 buffers of the kernel's sizes; None on success. */
static PyObject *evaluate_kernel(const kernel *k, const char *name, int kind, PyObject *oin, PyObject *oout) {
    enum { MAX_BUFFERS = 24 };
    PyObject *seq_in = PySequence_Fast(oin, "inputs must be a sequence");
    if (!seq_in) return NULL;
    PyObject *seq_out = PySequence_Fast(oout, "outputs must be a sequence");
    if (!seq_out) {
        Py_DECREF(seq_in);
        return NULL;
    }
    Py_ssize_t n_in = PySequence_Fast_GET_SIZE(seq_in), n_out = PySequence_Fast_GET_SIZE(seq_out);
    Py_buffer bufs[MAX_BUFFERS];
    Py_ssize_t n_got = 0;
    int ok = 0;
    casadi_int sz_arg = 0, sz_res = 0, sz_iw = 0, sz_w = 0;
    const casadi_real **arg = NULL;
    casadi_real **res = NULL, *w = NULL;
    casadi_int *iw = NULL;
    if (n_in != k->n_in() || n_out != k->n_out() || n_in + n_out > MAX_BUFFERS) {
        PyErr_Format(PyExc_ValueError, "%s kind %d takes %d inputs and %d outputs", name, kind, (int)k->n_in(),
                     (int)k->n_out());
        goto done;
    }
    k->work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    arg = malloc(sizeof(*arg) * (size_t)(sz_arg + 1));
    res = malloc(sizeof(*res) * (size_t)(sz_res + 1));
    iw = malloc(sizeof(*iw) * (size_t)(sz_iw + 1));
    w = malloc(sizeof(*w) * (size_t)(sz_w + 1));
    if (!arg || !res || !iw || !w) {
        PyErr_NoMemory();
        goto done;
    }
    for (Py_ssize_t i = 0; i < n_in + n_out; i++) {
        int is_out = i >= n_in;
        Py_ssize_t j = is_out ? i - n_in : i;
        PyObject *o = is_out ? PySequence_Fast_GET_ITEM(seq_out, j) : PySequence_Fast_GET_ITEM(seq_in, j);
        Py_ssize_t need = sparsity_numel(is_out ? k->sparsity_out((casadi_int)j) : k->sparsity_in((casadi_int)j));
        char what[32];
        snprintf(what, sizeof what, "%s[%d]", is_out ? "outputs" : "inputs", (int)j);
        if (!get_doubles(o, &bufs[i], is_out, need, what)) goto done;
        n_got++;
        if (is_out) res[j] = bufs[i].buf;
        else arg[j] = bufs[i].buf;
    }
    k->eval(arg, res, iw, w, 0);
    ok = 1;
done:
    for (Py_ssize_t i = 0; i < n_got; i++) PyBuffer_Release(&bufs[i]);
    free(arg);
    free(res);
    free(iw);
    free(w);
    Py_DECREF(seq_in);
    Py_DECREF(seq_out);
    if (!ok) return NULL;
    Py_RETURN_NONE;
}

#endif

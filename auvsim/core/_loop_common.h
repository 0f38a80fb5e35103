/*
 * What the two C loops share (auvsim/core/_core.c's rollout and auvsim/tune/_sensitivity.c's sens_rollout):
 * the shape of a generated CasADi kernel, the float64 buffer check, the event codes, and the event
 * checks of one step with the order in which they apply.  Included by both extensions; every
 * function is static, so each extension has its own copy and nothing is exported.
 * Include after Python.h and a generated header that defines casadi_real and casadi_int.
 */
#ifndef AUVSIM_LOOP_COMMON_H
#define AUVSIM_LOOP_COMMON_H

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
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

/*
 * The exogenous rows of a chunk of n steps (rows 0 .. 2n at the half steps), in one of two forms:
 *  - one array of 2n+1 full rows of nexo doubles;
 *  - split, the tuple (jet, njet, env, env_constant): the first njet columns of every row from
 *    `jet` ((2n+1) x njet: a reference jet that many runs share, read in place), the other
 *    nexo - njet columns from `env` (2n+1 rows, or a single row for every time if env_constant);
 *    the tuple (jet, njet, env, env_constant, weights, offset) adds the shaped start to the jet of
 *    the first nb rows: weights is nb x L, offset has m entries, and column k m + j of row r gets
 *    weights[r][k] * offset[j] (auvsim.signals.references.add_blend_rows, the same products and sums).
 * exo_stage() gives the three stage rows of step i; split rows are assembled into three scratch
 * rows, and a step that follows the previous one reuses its last row as its first.
 */
typedef struct {
    Py_buffer full, jet, env, weights, offset;
    int split, env_constant, have_full, have_jet, have_env, have_blend;
    Py_ssize_t nexo, njet;
    Py_ssize_t blend_rows, blend_levels, blend_width; /* nb, L, m (blend_rows 0: no blend) */
    Py_ssize_t staged; /* the step whose rows the scratch holds (-2: none) */
    double *scratch;   /* 3 * nexo */
    double *rows[3];
} exo_rows;

static void exo_close(exo_rows *ex) {
    if (ex->have_full) PyBuffer_Release(&ex->full);
    if (ex->have_jet) PyBuffer_Release(&ex->jet);
    if (ex->have_env) PyBuffer_Release(&ex->env);
    if (ex->have_blend) {
        PyBuffer_Release(&ex->weights);
        PyBuffer_Release(&ex->offset);
    }
    ex->have_full = ex->have_jet = ex->have_env = ex->have_blend = 0;
    free(ex->scratch);
    ex->scratch = NULL;
}

/* The blend of a split chunk: weights (nb x L, nb <= n_rows) and offset (m), with L m <= njet. */
static int exo_open_blend(exo_rows *ex, PyObject *oweights, PyObject *ooffset, Py_ssize_t n_rows) {
    if (!get_doubles(ooffset, &ex->offset, 0, 1, "exo blend offset")) return 0;
    if (!get_doubles(oweights, &ex->weights, 0, 0, "exo blend weights")) {
        PyBuffer_Release(&ex->offset);
        return 0;
    }
    ex->have_blend = 1;
    if (ex->weights.ndim != 2) {
        PyErr_SetString(PyExc_ValueError, "exo blend weights: expected rows x levels (2 dimensions)");
        return 0;
    }
    ex->blend_rows = ex->weights.shape[0];
    ex->blend_levels = ex->weights.shape[1];
    ex->blend_width = ex->offset.len / (Py_ssize_t)sizeof(double);
    if (ex->blend_rows > n_rows || ex->blend_levels * ex->blend_width > ex->njet) {
        PyErr_Format(PyExc_ValueError, "exo blend: %zd rows of %zd levels x %zd do not fit %zd rows of %zd jet columns",
                     ex->blend_rows, ex->blend_levels, ex->blend_width, n_rows, ex->njet);
        return 0;
    }
    return 1;
}

static int exo_open(PyObject *obj, Py_ssize_t n_steps, Py_ssize_t nexo, exo_rows *ex) {
    Py_ssize_t n_rows = 2 * n_steps + 1;
    memset(ex, 0, sizeof(*ex));
    ex->nexo = nexo;
    ex->staged = -2;
    if (!PyTuple_Check(obj)) {
        if (!get_doubles(obj, &ex->full, 0, n_rows * nexo, "exo")) return 0;
        ex->have_full = 1;
        return 1;
    }
    PyObject *ojet, *oenv, *oweights = NULL, *ooffset = NULL;
    if (!PyArg_ParseTuple(obj, "OnOp|OO", &ojet, &ex->njet, &oenv, &ex->env_constant, &oweights, &ooffset))
        return 0;
    if (oweights != NULL && ooffset == NULL) {
        PyErr_SetString(PyExc_TypeError, "exo: the blend needs both weights and offset");
        return 0;
    }
    if (ex->njet < 1 || ex->njet > nexo) {
        PyErr_Format(PyExc_ValueError, "exo: njet must be from 1 to %zd, got %zd", nexo, ex->njet);
        return 0;
    }
    Py_ssize_t nenv = nexo - ex->njet;
    ex->split = 1;
    if (!get_doubles(ojet, &ex->jet, 0, n_rows * ex->njet, "exo jet")) return 0;
    ex->have_jet = 1;
    if (!get_doubles(oenv, &ex->env, 0, (ex->env_constant ? 1 : n_rows) * nenv, "exo env")) {
        exo_close(ex);
        return 0;
    }
    ex->have_env = 1;
    if (oweights != NULL && !exo_open_blend(ex, oweights, ooffset, n_rows)) {
        exo_close(ex);
        return 0;
    }
    ex->scratch = malloc(sizeof(double) * (size_t)(3 * nexo + 1));
    if (!ex->scratch) {
        exo_close(ex);
        PyErr_NoMemory();
        return 0;
    }
    for (int k = 0; k < 3; k++) {
        ex->rows[k] = ex->scratch + (size_t)k * (size_t)nexo;
        if (ex->env_constant) memcpy(ex->rows[k] + ex->njet, ex->env.buf, sizeof(double) * (size_t)nenv);
    }
    return 1;
}

static void exo_fill(const exo_rows *ex, Py_ssize_t row, double *dst) {
    Py_ssize_t nenv = ex->nexo - ex->njet;
    memcpy(dst, (const double *)ex->jet.buf + (size_t)row * (size_t)ex->njet, sizeof(double) * (size_t)ex->njet);
    if (row < ex->blend_rows) {
        const double *w = (const double *)ex->weights.buf + (size_t)row * (size_t)ex->blend_levels;
        const double *offset = (const double *)ex->offset.buf;
        for (Py_ssize_t k = 0; k < ex->blend_levels; k++)
            for (Py_ssize_t j = 0; j < ex->blend_width; j++) {
                double product = w[k] * offset[j];
                dst[k * ex->blend_width + j] += product;
            }
    }
    if (!ex->env_constant)
        memcpy(dst + ex->njet, (const double *)ex->env.buf + (size_t)row * (size_t)nenv,
               sizeof(double) * (size_t)nenv);
}

/* The rows of step i at t_i, t_i + h/2, t_i + h. */
static void exo_stage(exo_rows *ex, Py_ssize_t i, const double *e[3]) {
    if (!ex->split) {
        const double *base = (const double *)ex->full.buf + (size_t)(2 * i) * (size_t)ex->nexo;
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

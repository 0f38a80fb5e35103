/*
 * auvsim.core._core: a thin C wrapper over the CasADi-generated closed-loop functions.
 *
 * Only the buffer protocol is used (no NumPy C API).  rollout() advances many
 * RK4 steps in one call, with the GIL released, writing the recorded states
 * and outputs straight into caller-owned arrays and accumulating the online
 * metrics (the "monitor"); evaluate() calls one generated function once.
 * The generated code is in ../generated/.  Vector sizes are read from each
 * variant's generated functions, and every position in a vector is passed in
 * by the caller, who reads it from the manifest: this file holds no layout.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "auvsim_families.h"
#include "auvsim_registry.h"
#include "_loop_common.h"

/* The generated function kinds, in the order of auvsim.manifest.KIND_INDEX. */
enum { K_RHS, K_STEP, K_CONTROL, K_OUTPUTS, K_STEP_RECORD, K_AUX, N_KINDS };

typedef struct {
    const char *name;
    kernel k[N_KINDS];
} variant;

#define VARIANT_ENTRY(v)                                                                                    \
    {#v,                                                                                                    \
     {KERNEL(v, rhs), KERNEL(v, step), KERNEL(v, control), KERNEL(v, outputs), KERNEL(v, step_record),     \
      KERNEL(v, aux)}},

static const variant VARIANTS[] = {AUVSIM_VARIANTS(VARIANT_ENTRY)};
#define N_VARIANTS ((int)(sizeof(VARIANTS) / sizeof(VARIANTS[0])))


static Py_ssize_t numel_in(const kernel *k, int i) { return (Py_ssize_t)sparsity_numel(k->sparsity_in(i)); }
static Py_ssize_t numel_out(const kernel *k, int i) { return (Py_ssize_t)sparsity_numel(k->sparsity_out(i)); }

/* Sizes of one variant, read from its step and step_record functions. */
typedef struct {
    Py_ssize_t nx, nexo, np, nhold, naux, ny, ncontrol;
} sizes;

static sizes variant_sizes(const variant *v) {
    sizes s;
    s.nx = numel_in(&v->k[K_STEP], 0);
    s.nexo = numel_in(&v->k[K_STEP], 1);
    s.np = numel_in(&v->k[K_STEP], 4);
    s.nhold = numel_in(&v->k[K_STEP], 5);
    s.naux = numel_out(&v->k[K_STEP], 1);
    s.ny = numel_out(&v->k[K_STEP_RECORD], 2);
    s.ncontrol = numel_out(&v->k[K_CONTROL], 0);
    return s;
}

/* Work memory big enough for every kernel of a variant, and the loop's scratch vectors. */
typedef struct {
    const casadi_real **arg;
    casadi_real **res;
    casadi_int *iw;
    casadi_real *w;
    double *x_next, *aux, *control;
} workspace;

static void workspace_free(workspace *ws) {
    free(ws->arg);
    free(ws->res);
    free(ws->iw);
    free(ws->w);
    free(ws->x_next);
    free(ws->aux);
    free(ws->control);
}

static int workspace_alloc(const variant *v, workspace *ws) {
    casadi_int n_arg = 0, n_res = 0, n_iw = 0, n_w = 0;
    for (int k = 0; k < N_KINDS; k++) {
        casadi_int a, r, i, w;
        v->k[k].work(&a, &r, &i, &w);
        if (a > n_arg) n_arg = a;
        if (r > n_res) n_res = r;
        if (i > n_iw) n_iw = i;
        if (w > n_w) n_w = w;
    }
    sizes s = variant_sizes(v);
    memset(ws, 0, sizeof(*ws));
    ws->arg = malloc(sizeof(*ws->arg) * (size_t)(n_arg + 1));
    ws->res = malloc(sizeof(*ws->res) * (size_t)(n_res + 1));
    ws->iw = malloc(sizeof(*ws->iw) * (size_t)(n_iw + 1));
    ws->w = malloc(sizeof(*ws->w) * (size_t)(n_w + 1));
    ws->x_next = malloc(sizeof(double) * (size_t)(s.nx + 1));
    ws->aux = malloc(sizeof(double) * (size_t)(s.naux + 1));
    ws->control = malloc(sizeof(double) * (size_t)(s.ncontrol + 1));
    if (ws->arg && ws->res && ws->iw && ws->w && ws->x_next && ws->aux && ws->control) return 1;
    workspace_free(ws);
    return 0;
}

static int run_kernel(const kernel *k, workspace *ws) { return k->eval(ws->arg, ws->res, ws->iw, ws->w, 0); }

static const variant *get_variant(int index) {
    if (index < 0 || index >= N_VARIANTS) {
        PyErr_Format(PyExc_IndexError, "variant index %d out of range [0, %d)", index, N_VARIANTS);
        return NULL;
    }
    return &VARIANTS[index];
}

/* Sensors: channel c (plant state state_start + c) is sampled every periods[c] steps
 * (0: never) into hold[meas_start + c], with the error exo[noise_start + c] of that step. */
typedef struct {
    const double *periods;
    Py_ssize_t n_channels, meas_start, state_start, noise_start;
} sensors;

/* Online metrics: per segment of the horizon (segments start at the given global step
 * indices), per auxiliary channel: max, min, sum, sum of squares; and the count of steps.
 * The caller's stats are laid out segment x channel x statistic; the loop accumulates the segment
 * it is in as four rows of channels (`acc`: max, min, sum, sum of squares), updated in blocks that
 * the compiler vectorises (monitor_accumulate), and writes them back when the segment changes and when the call ends. */
typedef struct {
    double *stats;        /* n_segments * naux * 4 */
    double *counts;       /* n_segments */
    const double *starts; /* n_segments, increasing, starts[0] <= step0 */
    Py_ssize_t n_segments, naux;
    Py_ssize_t loaded;    /* the segment held in acc and count (-1: none) */
    double *acc;          /* 4 * naux */
    double count;         /* the loaded segment's count */
    Py_ssize_t lo[4], hi[4]; /* statistic k is accumulated for the channels lo[k] .. hi[k] - 1 */
} monitor;

typedef struct {
    Py_ssize_t steps_done, n_recorded;
    int event;
} rollout_result;

static void monitor_store(monitor *m) {
    if (m->loaded < 0) return;
    double *st = m->stats + (size_t)m->loaded * (size_t)m->naux * 4;
    for (Py_ssize_t c = 0; c < m->naux; c++)
        for (int k = 0; k < 4; k++) st[4 * c + k] = m->acc[(size_t)k * (size_t)m->naux + (size_t)c];
    m->counts[m->loaded] = m->count;
    m->loaded = -1;
}

static void monitor_load(monitor *m, Py_ssize_t segment) {
    const double *st = m->stats + (size_t)segment * (size_t)m->naux * 4;
    for (Py_ssize_t c = 0; c < m->naux; c++)
        for (int k = 0; k < 4; k++) m->acc[(size_t)k * (size_t)m->naux + (size_t)c] = st[4 * c + k];
    m->count = m->counts[segment];
    m->loaded = segment;
}

/* One step's channels into the loaded segment's rows, each statistic over its range of channels
 * (all of them, or those the metrics need): the first value of the segment sets max and min;
 * after it, blocks of MONITOR_BLOCK channels with a fixed inner trip count, which gcc vectorises
 * at -O2 (maxpd, minpd, addpd, mulpd: elementwise, so bit for bit the scalar loop's results).
 * a > m ? a : m keeps m when either is NaN. */
#define MONITOR_BLOCK 4
/* Not inlined: inlined into monitor_add, whose four rows share one buffer, it loses restrict. */
#if defined(__GNUC__)
#define MONITOR_NOINLINE __attribute__((noinline))
#else
#define MONITOR_NOINLINE
#endif
#define MONITOR_OVER(lo, hi, c, body)                                                 \
    do {                                                                              \
        Py_ssize_t c, block_end_ = (lo) + ((hi) - (lo)) / MONITOR_BLOCK * MONITOR_BLOCK; \
        for (Py_ssize_t b_ = (lo); b_ < block_end_; b_ += MONITOR_BLOCK)               \
            for (int j_ = 0; j_ < MONITOR_BLOCK; j_++) {                              \
                c = b_ + j_;                                                          \
                body;                                                                 \
            }                                                                         \
        for (c = block_end_; c < (hi); c++) {                                         \
            body;                                                                     \
        }                                                                             \
    } while (0)

MONITOR_NOINLINE static void monitor_accumulate(const Py_ssize_t *lo, const Py_ssize_t *hi, int first,
                                                const double *restrict aux, double *restrict mx,
                                                double *restrict mn, double *restrict sum, double *restrict sq) {
    if (first) {
        for (Py_ssize_t c = lo[0]; c < hi[0]; c++) mx[c] = aux[c];
        for (Py_ssize_t c = lo[1]; c < hi[1]; c++) mn[c] = aux[c];
    }
    MONITOR_OVER(lo[0], hi[0], c, mx[c] = aux[c] > mx[c] ? aux[c] : mx[c]);
    MONITOR_OVER(lo[1], hi[1], c, mn[c] = aux[c] < mn[c] ? aux[c] : mn[c]);
    MONITOR_OVER(lo[2], hi[2], c, sum[c] += aux[c]);
    MONITOR_OVER(lo[3], hi[3], c, sq[c] += aux[c] * aux[c]);
}

static void monitor_add(monitor *m, Py_ssize_t *segment, Py_ssize_t global, const double *restrict aux) {
    if (m->n_segments == 0) return;
    while (*segment + 1 < m->n_segments && (double)global >= m->starts[*segment + 1]) (*segment)++;
    if (m->loaded != *segment) {
        monitor_store(m);
        monitor_load(m, *segment);
    }
    const Py_ssize_t n = m->naux;
    monitor_accumulate(m->lo, m->hi, m->count == 0.0, aux, m->acc, m->acc + n, m->acc + 2 * n, m->acc + 3 * n);
    m->count += 1.0;
}

/* The channel range of every statistic: (lo_0, hi_0, .., lo_3, hi_3) as 8 doubles, or NULL: all. */
static int monitor_ranges(PyObject *obj, Py_ssize_t naux, monitor *m) {
    for (int k = 0; k < 4; k++) {
        m->lo[k] = 0;
        m->hi[k] = naux;
    }
    if (obj == NULL || obj == Py_None) return 1;
    Py_buffer view;
    if (!get_doubles(obj, &view, 0, 8, "monitor ranges")) return 0;
    const double *r = view.buf;
    int ok = 1;
    for (int k = 0; k < 4; k++) {
        double lo = r[2 * k], hi = r[2 * k + 1];
        if (!(lo >= 0 && lo <= hi && hi <= (double)naux) || lo != floor(lo) || hi != floor(hi)) ok = 0;
        else {
            m->lo[k] = (Py_ssize_t)lo;
            m->hi[k] = (Py_ssize_t)hi;
        }
    }
    PyBuffer_Release(&view);
    if (!ok) PyErr_Format(PyExc_ValueError, "monitor ranges: whole numbers 0 <= lo <= hi <= %zd required", naux);
    return ok;
}

/*
 * The hot loop.  Step i (global index step0 + i) takes x_i to x_{i+1} with
 * the exogenous rows 2i, 2i+1, 2i+2 (stage times t_i, t_i + h/2, t_i + h).
 * With sampling.every > 0 the applied input is sampled every that many steps
 * and held (zero-order hold).  Rows are recorded where the global index is a
 * multiple of record_every.  Stops at the first event, keeping the last
 * accepted state: a non-finite state or det(I - G) (the step is rejected),
 * a step that leaves the model's domain, abs(theta) >= theta_domain (rejected:
 * the step diverged), abs(det(I - G)) < det_threshold or (if
 * det_sign_change) a sign change of det(I - G) between two steps (rejected),
 * or abs(theta) >= theta_limit (accepted: the limit was reached).  The
 * auxiliary outputs at the start of every accepted step go into the monitor.
 */
static rollout_result rollout_loop(const variant *v, const sizes *sz, workspace *ws, double *x, exo_rows *exo,
                                   const double *p, double *hold, double *det_prev, Py_ssize_t n_steps, double h,
                                   Py_ssize_t step0, Py_ssize_t record_every, double *rec_x, double *rec_y,
                                   Py_ssize_t rec_capacity, const checks *ck, const sampling *sm, const sensors *se,
                                   monitor *mon) {
    rollout_result out = {0, 0, EV_NONE};
    Py_ssize_t segment = 0;
    double *x_next = ws->x_next, *aux = ws->aux, *control = ws->control;
    for (Py_ssize_t i = 0; i < n_steps; i++) {
        const double *e[3];
        exo_stage(exo, i, e);
        const double *e0 = e[0];
        Py_ssize_t global = step0 + i;
        for (Py_ssize_t c = 0; c < se->n_channels; c++) {
            Py_ssize_t period = (Py_ssize_t)se->periods[c];
            if (period > 0 && global % period == 0)
                hold[se->meas_start + c] = x[se->state_start + c] + e0[se->noise_start + c];
        }
        if (sm->every > 0 && global % sm->every == 0) {
            ws->arg[0] = x; ws->arg[1] = e0; ws->arg[2] = p; ws->arg[3] = hold;
            ws->res[0] = control;
            run_kernel(&v->k[K_CONTROL], ws);
            hold[sm->flag_index] = 1.0;
            for (Py_ssize_t j = 0; j < sm->ntau; j++) hold[sm->tau_start + j] = control[sm->applied_start + j];
        }
        ws->arg[0] = x; ws->arg[1] = e[0]; ws->arg[2] = e[1]; ws->arg[3] = e[2];
        ws->arg[4] = p; ws->arg[5] = hold; ws->arg[6] = &h;
        ws->res[0] = x_next; ws->res[1] = aux;
        int recorded = global % record_every == 0 && out.n_recorded < rec_capacity;
        if (recorded) {
            /* one kernel for the step and the outputs at its start (shared first stage) */
            memcpy(rec_x + (size_t)out.n_recorded * (size_t)sz->nx, x, sizeof(double) * (size_t)sz->nx);
            ws->res[2] = rec_y + (size_t)out.n_recorded * (size_t)sz->ny;
            run_kernel(&v->k[K_STEP_RECORD], ws);
            out.n_recorded++;
        } else {
            run_kernel(&v->k[K_STEP], ws);
        }
        out.event = rejected_step(ck, aux[ck->det_index], det_prev, x_next, sz->nx);
        if (out.event != EV_NONE) return out;
        monitor_add(mon, &segment, global, aux);
        memcpy(x, x_next, sizeof(double) * (size_t)sz->nx);
        out.steps_done = i + 1;
        if (theta_limit_reached(ck, x)) {
            out.event = EV_THETA;
            return out;
        }
    }
    return out;
}

PyDoc_STRVAR(rollout_doc,
"rollout(variant, x, exo, p, hold, det_prev, n_steps, h, step0, record_every, rec_x, rec_y,\n"
"        checks, sampling, sensors, monitor)\n"
"--\n\n"
"Advance up to n_steps RK4 steps in C with the GIL released.\n\n"
"x (nx,), hold (nhold,) and det_prev (1,) are updated in place. exo holds\n"
"2*n_steps+1 rows of the exogenous signal at the half-step grid, or is the split\n"
"form (jet, njet, env, env_constant): the first njet columns of every row from jet,\n"
"the others from env (one row for all times if env_constant); (jet, njet, env,\n"
"env_constant, weights, offset) adds weights[r][k] * offset[j] to jet column\n"
"k * len(offset) + j of the first len(weights) rows (the shaped start). rec_x,\n"
"rec_y receive the recorded rows.\n"
"checks = (theta_index, theta_limit, theta_domain, det_index, det_threshold,\n"
"det_sign_change); sampling = (hold_every, flag_index, tau_start,\n"
"applied_start, ntau); sensors = None or (periods, meas_start, state_start,\n"
"noise_start): channel c sampled every periods[c] steps into hold; monitor =\n"
"None or (stats, counts, starts[, ranges]): per segment\n"
"(starting at the global steps `starts`) and auxiliary channel max, min, sum,\n"
"sum of squares, and the count of accepted steps, accumulated in place;\n"
"ranges (lo, hi) x 4: statistic k only for the channels lo .. hi - 1.\n"
"Returns (steps_done, event_code, n_recorded).");

static PyObject *py_rollout(PyObject *self, PyObject *args) {
    int vi;
    PyObject *ox, *oexo, *op, *ohold, *odet, *orx, *ory, *osen, *omon;
    Py_ssize_t n_steps, step0, record_every;
    double h;
    checks ck;
    sampling sm;
    if (!PyArg_ParseTuple(args, "iOOOOOndnnOO(nddndp)(nnnnn)OO", &vi, &ox, &oexo, &op, &ohold, &odet, &n_steps,
                          &h, &step0, &record_every, &orx, &ory, &ck.theta_index, &ck.theta_limit,
                          &ck.theta_domain, &ck.det_index, &ck.det_threshold, &ck.det_sign_change, &sm.every,
                          &sm.flag_index, &sm.tau_start, &sm.applied_start, &sm.ntau, &osen, &omon))
        return NULL;
    const variant *v = get_variant(vi);
    if (!v) return NULL;
    sizes sz = variant_sizes(v);
    if (n_steps < 0 || record_every < 1 || sm.every < 0 || step0 < 0) {
        PyErr_SetString(PyExc_ValueError, "n_steps, step0, hold_every >= 0 and record_every >= 1 required");
        return NULL;
    }
    if (ck.theta_index < 0 || ck.theta_index >= sz.nx || ck.det_index < 0 || ck.det_index >= sz.naux ||
        sm.flag_index < 0 || sm.flag_index >= sz.nhold || sm.ntau < 0 || sm.tau_start < 0 ||
        sm.tau_start + sm.ntau > sz.nhold || sm.applied_start < 0 || sm.applied_start + sm.ntau > sz.ncontrol) {
        PyErr_SetString(PyExc_IndexError, "a position in checks or sampling is outside its vector");
        return NULL;
    }
    exo_rows ex;
    Py_buffer bx, bp, bhold, bdet, brx, bry, bstats = {0}, bcounts = {0}, bstarts = {0}, bperiods = {0};
    int ok = 0, have_monitor = 0, have_sensors = 0;
    monitor mon = {NULL, NULL, NULL, 0, 0, -1, NULL, 0.0, {0, 0, 0, 0}, {0, 0, 0, 0}};
    sensors se = {NULL, 0, 0, 0, 0};
    if (osen != Py_None) {
        PyObject *oper;
        if (!PyArg_ParseTuple(osen, "Onnn", &oper, &se.meas_start, &se.state_start, &se.noise_start)) return NULL;
        if (!get_doubles(oper, &bperiods, 0, 1, "sensor periods")) return NULL;
        se.periods = bperiods.buf;
        se.n_channels = bperiods.len / (Py_ssize_t)sizeof(double);
        have_sensors = 1;
        if (se.meas_start < 0 || se.meas_start + se.n_channels > sz.nhold || se.state_start < 0 ||
            se.state_start + se.n_channels > sz.nx || se.noise_start < 0 || se.noise_start + se.n_channels > sz.nexo) {
            PyBuffer_Release(&bperiods);
            PyErr_SetString(PyExc_IndexError, "a sensor position is outside its vector");
            return NULL;
        }
    }
    if (!get_doubles(ox, &bx, 1, sz.nx, "x")) goto r_sen;
    if (!exo_open(oexo, n_steps, sz.nexo, &ex)) goto r_x;
    if (!get_doubles(op, &bp, 0, sz.np, "p")) goto r_exo;
    if (!get_doubles(ohold, &bhold, 1, sz.nhold, "hold")) goto r_p;
    if (!get_doubles(odet, &bdet, 1, 1, "det_prev")) goto r_hold;
    if (!get_doubles(orx, &brx, 1, 0, "rec_x")) goto r_det;
    if (!get_doubles(ory, &bry, 1, 0, "rec_y")) goto r_rx;
    if (omon != Py_None) {
        PyObject *os, *oc, *ost, *oranges = NULL;
        if (!PyArg_ParseTuple(omon, "OOO|O", &os, &oc, &ost, &oranges)) goto r_ry;
        if (!monitor_ranges(oranges, sz.naux, &mon)) goto r_ry;
        if (!get_doubles(ost, &bstarts, 0, 1, "monitor starts")) goto r_ry;
        Py_ssize_t nseg = bstarts.len / (Py_ssize_t)sizeof(double);
        if (!get_doubles(os, &bstats, 1, nseg * sz.naux * 4, "monitor stats")) {
            PyBuffer_Release(&bstarts);
            goto r_ry;
        }
        if (!get_doubles(oc, &bcounts, 1, nseg, "monitor counts")) {
            PyBuffer_Release(&bstats);
            PyBuffer_Release(&bstarts);
            goto r_ry;
        }
        mon.stats = bstats.buf;
        mon.counts = bcounts.buf;
        mon.starts = bstarts.buf;
        mon.n_segments = nseg;
        mon.naux = sz.naux;
        have_monitor = 1;
    }
    {
        Py_ssize_t cap_x = brx.len / (Py_ssize_t)(sizeof(double) * (size_t)sz.nx);
        Py_ssize_t cap_y = bry.len / (Py_ssize_t)(sizeof(double) * (size_t)sz.ny);
        Py_ssize_t capacity = cap_x < cap_y ? cap_x : cap_y;
        workspace ws;
        if (!workspace_alloc(v, &ws)) {
            PyErr_NoMemory();
            goto r_mon;
        }
        mon.acc = malloc(sizeof(double) * (size_t)(4 * sz.naux + 1));
        if (!mon.acc) {
            workspace_free(&ws);
            PyErr_NoMemory();
            goto r_mon;
        }
        rollout_result res;
        private_copy pc[3];
        double *const callers[3] = {bx.buf, bhold.buf, bdet.buf};
        const Py_ssize_t lengths[3] = {sz.nx, sz.nhold, 1};
        if (!private_open(pc, 3, callers, lengths)) {
            free(mon.acc);
            workspace_free(&ws);
            goto r_mon;
        }
        Py_BEGIN_ALLOW_THREADS
        res = rollout_loop(v, &sz, &ws, pc[0].local, &ex, bp.buf, pc[1].local, pc[2].local, n_steps, h, step0,
                           record_every, brx.buf, bry.buf, capacity, &ck, &sm, &se, &mon);
        monitor_store(&mon);
        private_close(pc, 3);
        Py_END_ALLOW_THREADS
        free(mon.acc);
        workspace_free(&ws);
        ok = 1;
        if (have_monitor) {
            PyBuffer_Release(&bcounts);
            PyBuffer_Release(&bstats);
            PyBuffer_Release(&bstarts);
            have_monitor = 0;
        }
        PyBuffer_Release(&bry);
        PyBuffer_Release(&brx);
        PyBuffer_Release(&bdet);
        PyBuffer_Release(&bhold);
        PyBuffer_Release(&bp);
        exo_close(&ex);
        PyBuffer_Release(&bx);
        if (have_sensors) PyBuffer_Release(&bperiods);
        return Py_BuildValue("nin", res.steps_done, res.event, res.n_recorded);
    }
r_mon:
    if (have_monitor) {
        PyBuffer_Release(&bcounts);
        PyBuffer_Release(&bstats);
        PyBuffer_Release(&bstarts);
    }
r_ry:
    PyBuffer_Release(&bry);
r_rx:
    PyBuffer_Release(&brx);
r_det:
    PyBuffer_Release(&bdet);
r_hold:
    PyBuffer_Release(&bhold);
r_p:
    PyBuffer_Release(&bp);
r_exo:
    exo_close(&ex);
r_x:
    PyBuffer_Release(&bx);
r_sen:
    if (have_sensors) PyBuffer_Release(&bperiods);
    (void)ok;
    return NULL;
}

PyDoc_STRVAR(evaluate_doc,
"evaluate(variant, kind, inputs, outputs)\n"
"--\n\n"
"Call one generated function once. kind: 0 rhs, 1 step, 2 control, 3 outputs,\n"
"4 step_record, 5 aux.\n"
"inputs and outputs are sequences of float64 buffers of the manifest's sizes.");

static PyObject *py_evaluate(PyObject *self, PyObject *args) {
    int vi, kind;
    PyObject *oin, *oout;
    if (!PyArg_ParseTuple(args, "iiOO", &vi, &kind, &oin, &oout)) return NULL;
    const variant *v = get_variant(vi);
    if (!v) return NULL;
    if (kind < 0 || kind >= N_KINDS) {
        PyErr_Format(PyExc_IndexError, "kind %d out of range [0, %d)", kind, N_KINDS);
        return NULL;
    }
    return evaluate_kernel(&v->k[kind], v->name, kind, oin, oout);
}

static PyObject *py_variants(PyObject *self, PyObject *noargs) {
    PyObject *names = PyTuple_New(N_VARIANTS);
    if (!names) return NULL;
    for (int i = 0; i < N_VARIANTS; i++) PyTuple_SET_ITEM(names, i, PyUnicode_FromString(VARIANTS[i].name));
    return names;
}

static PyObject *py_sizes(PyObject *self, PyObject *args) {
    int vi;
    if (!PyArg_ParseTuple(args, "i", &vi)) return NULL;
    const variant *v = get_variant(vi);
    if (!v) return NULL;
    sizes s = variant_sizes(v);
    return Py_BuildValue("{s:n,s:n,s:n,s:n,s:n,s:n,s:n}", "state", s.nx, "exo", s.nexo, "param", s.np, "hold",
                         s.nhold, "step_aux", s.naux, "output", s.ny, "control", s.ncontrol);
}

static PyObject *py_casadi_version(PyObject *self, PyObject *noargs) {
    int major, minor, patch;
    auvsim_generated_casadi_version(&major, &minor, &patch);
    return PyUnicode_FromFormat("%d.%d.%d", major, minor, patch);
}

static PyMethodDef methods[] = {
    {"rollout", py_rollout, METH_VARARGS, rollout_doc},
    {"evaluate", py_evaluate, METH_VARARGS, evaluate_doc},
    {"variants", py_variants, METH_NOARGS, "Names of the compiled variants, in index order."},
    {"sizes", py_sizes, METH_VARARGS, "sizes(variant): the vector sizes of a variant's generated functions."},
    {"casadi_version", py_casadi_version, METH_NOARGS, "CasADi version that generated the code."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_core", "Compiled closed-loop kernels of auvsim (generated by CasADi).",
    -1, methods,
};

PyMODINIT_FUNC PyInit__core(void) { return PyModule_Create(&module); }

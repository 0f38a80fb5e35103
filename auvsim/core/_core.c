/*
 * auvsim.core._core: a thin C wrapper over the CasADi-generated closed-loop functions.
 *
 * Only the buffer protocol is used (no NumPy C API).  rollout() advances many
 * RK4 steps in one call, with the GIL released, writing the recorded states
 * and outputs straight into caller-owned arrays and accumulating the online
 * metrics (the "monitor"); evaluate() calls one generated function once.
 * The generated code is in ../../generated/.  Vector sizes are read from each
 * variant's generated functions, and every position in a vector comes in the
 * run's loop settings (named entries, generated/auvsim_loop.h), which the caller
 * builds from the manifest: this file holds no layout.  Every argument of
 * rollout() is a keyword argument (auvsim.scenario.run_inputs.RunInputs).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "auvsim_families.h"
#include "auvsim_lanes.h"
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

/* The navigation filters (one per family that has one; the loop setting navigation_filter - 1). */
#define NAVIGATION_ENTRY(family) KERNEL(navigation, family),
static const kernel NAVIGATION_FILTERS[] = {AUVSIM_NAVIGATION_FILTERS(NAVIGATION_ENTRY)};
#define N_NAVIGATION ((Py_ssize_t)(sizeof(NAVIGATION_FILTERS) / sizeof(NAVIGATION_FILTERS[0])))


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
    double *nav_next, *fresh; /* the navigation filter's output and the sensors' fresh flags (NULL: no filter) */
} workspace;

static void workspace_free(workspace *ws) {
    free(ws->arg);
    free(ws->res);
    free(ws->iw);
    free(ws->w);
    free(ws->x_next);
    free(ws->aux);
    free(ws->control);
    free(ws->nav_next);
    free(ws->fresh);
}

static void work_max(const kernel *k, casadi_int *n_arg, casadi_int *n_res, casadi_int *n_iw, casadi_int *n_w) {
    casadi_int a, r, i, w;
    k->work(&a, &r, &i, &w);
    if (a > *n_arg) *n_arg = a;
    if (r > *n_res) *n_res = r;
    if (i > *n_iw) *n_iw = i;
    if (w > *n_w) *n_w = w;
}

/* nav: the navigation filter of the run, or NULL. */
static int workspace_alloc(const variant *v, const kernel *nav, workspace *ws) {
    casadi_int n_arg = 0, n_res = 0, n_iw = 0, n_w = 0;
    for (int k = 0; k < N_KINDS; k++) work_max(&v->k[k], &n_arg, &n_res, &n_iw, &n_w);
    if (nav) work_max(nav, &n_arg, &n_res, &n_iw, &n_w);
    sizes s = variant_sizes(v);
    memset(ws, 0, sizeof(*ws));
    ws->arg = malloc(sizeof(*ws->arg) * (size_t)(n_arg + 1));
    ws->res = malloc(sizeof(*ws->res) * (size_t)(n_res + 1));
    ws->iw = malloc(sizeof(*ws->iw) * (size_t)(n_iw + 1));
    ws->w = malloc(sizeof(*ws->w) * (size_t)(n_w + 1));
    ws->x_next = malloc(sizeof(double) * (size_t)(s.nx + 1));
    ws->aux = malloc(sizeof(double) * (size_t)(s.naux + 1));
    ws->control = malloc(sizeof(double) * (size_t)(s.ncontrol + 1));
    if (nav) {
        ws->nav_next = malloc(sizeof(double) * (size_t)(numel_out(nav, 0) + 1));
        ws->fresh = malloc(sizeof(double) * (size_t)(numel_in(nav, 1) + 1));
        if (!ws->nav_next || !ws->fresh) {
            workspace_free(ws);
            return 0;
        }
    }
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
/* The navigation filter of a rollout (kernel NULL: none): its vector (updated in place), its settings and
 * the rows its records go to (rec NULL: none). */
typedef struct {
    const kernel *k;
    double *nav, *rec;
    const double *np;
    Py_ssize_t n_nav;
} nav_run;

/* At a filter instant (ws->fresh: the flags of the sensors sampled at this step), the filter, which writes
 * its estimate where the controller reads the measured state (the hold's measured group); the true state
 * goes to its record's NEES only. */
static void navigate(const nav_run *nr, const loop_settings *ls, workspace *ws, const double *x, double *hold) {
    const sensors *se = &ls->se;
    ws->arg[0] = nr->nav; ws->arg[1] = ws->fresh; ws->arg[2] = x + se->state_start; ws->arg[3] = nr->np;
    ws->res[0] = ws->nav_next; ws->res[1] = hold + se->meas_start;
    run_kernel(nr->k, ws);
    memcpy(nr->nav, ws->nav_next, sizeof(double) * (size_t)nr->n_nav);
}

/* At a sampling instant of the zero-order hold, the control kernel's applied input into the hold. */
static void sample_hold(const variant *v, const sampling *sm, workspace *ws, Py_ssize_t global, const double *x,
                        const double *e0, const double *p, double *hold) {
    if (!(sm->every > 0 && global % sm->every == 0)) return;
    ws->arg[0] = x; ws->arg[1] = e0; ws->arg[2] = p; ws->arg[3] = hold;
    ws->res[0] = ws->control;
    run_kernel(&v->k[K_CONTROL], ws);
    hold[sm->flag_index] = 1.0;
    for (Py_ssize_t j = 0; j < sm->ntau; j++) hold[sm->tau_start + j] = ws->control[sm->applied_start + j];
}

static rollout_result rollout_loop(const variant *v, const sizes *sz, workspace *ws, const loop_settings *ls,
                                   double *x, exo_rows *exo, const double *p, double *hold, double *det_prev,
                                   Py_ssize_t n_steps, Py_ssize_t step0, Py_ssize_t record_every, double *rec_x,
                                   double *rec_y, Py_ssize_t rec_capacity, monitor *mon, const nav_run *nr) {
    rollout_result out = {0, 0, EV_NONE};
    const checks *ck = &ls->ck;
    const sampling *sm = &ls->sm;
    const sensors *se = &ls->se;
    const navigation *nv = &ls->nv;
    double h = ls->h;
    Py_ssize_t segment = 0;
    double *x_next = ws->x_next, *aux = ws->aux;
    /* the sensors' samples: to the controller (the hold), or to the navigation filter with their fresh flags */
    double *samples = nr->k ? nr->nav + nv->raw_start : hold + se->meas_start;
    double *fresh = nr->k ? ws->fresh : NULL;
    for (Py_ssize_t i = 0; i < n_steps; i++) {
        const double *e[3];
        exo_stage(exo, i, e);
        const double *e0 = e[0];
        Py_ssize_t global = step0 + i;
        sample_sensors(se, global, e0, x, samples, fresh);
        if (nr->k && global % nv->every == 0) navigate(nr, ls, ws, x, hold);
        sample_hold(v, sm, ws, global, x, e0, p, hold);
        ws->arg[0] = x; ws->arg[1] = e[0]; ws->arg[2] = e[1]; ws->arg[3] = e[2];
        ws->arg[4] = p; ws->arg[5] = hold; ws->arg[6] = &h;
        ws->res[0] = x_next; ws->res[1] = aux;
        int recorded = global % record_every == 0 && out.n_recorded < rec_capacity;
        if (recorded) {
            /* one kernel for the step and the outputs at its start (shared first stage) */
            memcpy(rec_x + (size_t)out.n_recorded * (size_t)sz->nx, x, sizeof(double) * (size_t)sz->nx);
            ws->res[2] = rec_y + (size_t)out.n_recorded * (size_t)sz->ny;
            run_kernel(&v->k[K_STEP_RECORD], ws);
            if (nr->rec)
                memcpy(nr->rec + (size_t)out.n_recorded * (size_t)nv->record_size, nr->nav + nv->record_start,
                       sizeof(double) * (size_t)nv->record_size);
            out.n_recorded++;
        } else {
            run_kernel(&v->k[K_STEP], ws);
        }
        out.event = rejected_step(ck, aux[ck->det_index], det_prev, x_next, sz->nx);
        if (out.event != EV_NONE) return out;
        monitor_add(mon, &segment, global, aux);
        if (nr->k) { /* the applied surge force, for the model-aided prediction to the next instant */
            nr->nav[nv->force_start] += aux[nv->force_index];
            nr->nav[nv->force_start + 1] += 1.0;
        }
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
"rollout(*, variant, settings, p, x, hold, det_prev, n_steps, step0, record_every=2**62, rec_x=None,\n"
"        rec_y=None, rows=None, jet=None, env=None, env_constant=False, blend_weights=None,\n"
"        blend_offset=None, monitor_stats=None, monitor_counts=None, monitor_starts=None,\n"
"        monitor_ranges=None, navigation=None, navigation_parameters=None, rec_navigation=None)\n"
"--\n\n"
"Advance up to n_steps RK4 steps in C with the GIL released (keyword arguments only).\n\n"
"settings: the run's loop settings (the manifest's layout `loop`: the step, the event checks, the\n"
"hold and the sensors; auvsim.scenario.run_inputs). x (nx,), hold (nhold,) and det_prev (1,) are\n"
"updated in place; p is the parameter vector. The exogenous rows of the 2*n_steps+1 half steps are\n"
"rows= (whole rows), or jet= (the first columns of every row) and env= (the others, one row for all\n"
"times if env_constant), with blend_weights[r][k] * blend_offset[j] added to jet column\n"
"k * len(offset) + j of the first len(weights) rows (the shaped start). Rows are recorded into rec_x,\n"
"rec_y where the global step is a multiple of record_every. monitor_stats, monitor_counts and\n"
"monitor_starts (and optionally monitor_ranges, (lo, hi) x 4: statistic k only for the channels\n"
"lo .. hi - 1) accumulate per segment (starting at the global steps monitor_starts) and auxiliary\n"
"channel the max, min, sum and sum of squares, and the count of accepted steps, in place.\n"
"With the settings' navigation_filter > 0, navigation (the filter's vector, updated in place) and\n"
"navigation_parameters are required: the sensors' samples go to the filter, which runs every\n"
"navigation_every steps and writes its estimate into the hold's measured group; rec_navigation, if\n"
"given, gets the record part of the filter's vector at every recorded row.\n"
"Returns (steps_done, event_code, n_recorded).");

/* The monitor of a call: monitor_stats, monitor_counts, monitor_starts (all three or none) and ranges. */
static int monitor_open(buffer_set *bs, PyObject *ostats, PyObject *ocounts, PyObject *ostarts, PyObject *oranges,
                        Py_ssize_t naux, monitor *mon) {
    if (!ostats && !ocounts && !ostarts && !oranges) return 1;
    if (!ostats || !ocounts || !ostarts) {
        PyErr_SetString(PyExc_TypeError, "the monitor needs monitor_stats, monitor_counts and monitor_starts");
        return 0;
    }
    if (!monitor_ranges(oranges, naux, mon)) return 0;
    if (!(mon->starts = buffer_get(bs, ostarts, 0, 1, "monitor_starts"))) return 0;
    Py_ssize_t nseg = buffer_last_len(bs);
    if (!(mon->stats = buffer_get(bs, ostats, 1, nseg * naux * 4, "monitor_stats"))) return 0;
    if (!(mon->counts = buffer_get(bs, ocounts, 1, nseg, "monitor_counts"))) return 0;
    mon->n_segments = nseg;
    mon->naux = naux;
    return 1;
}

static char *rollout_keywords[] = {"variant", "settings", "p", "x", "hold", "det_prev", "n_steps", "step0",
                                   "record_every", "rec_x", "rec_y", "rows", "jet", "env", "env_constant",
                                   "blend_weights", "blend_offset", "monitor_stats", "monitor_counts",
                                   "monitor_starts", "monitor_ranges", "navigation", "navigation_parameters",
                                   "rec_navigation", NULL};

/* The navigation filter of a call (docs/navigation.md §5), checked against the settings' positions;
 * rec_navigation's rows may lower the record's capacity. */
static int navigation_open(buffer_set *bs, const loop_settings *ls, PyObject *onav, PyObject *onp, PyObject *orec,
                           Py_ssize_t *capacity, nav_run *nr) {
    const navigation *nv = &ls->nv;
    memset(nr, 0, sizeof(*nr));
    if (nv->filter == 0) {
        if (onav || onp || orec) {
            PyErr_SetString(PyExc_TypeError, "navigation buffers given, but the loop settings have no navigation filter");
            return 0;
        }
        return 1;
    }
    if (nv->filter > N_NAVIGATION) {
        PyErr_Format(PyExc_ValueError, "loop settings: navigation_filter %zd out of range [0, %zd]", nv->filter,
                     N_NAVIGATION);
        return 0;
    }
    if (!onav || !onp) {
        PyErr_SetString(PyExc_TypeError, "the loop settings' navigation filter needs navigation and navigation_parameters");
        return 0;
    }
    nr->k = &NAVIGATION_FILTERS[nv->filter - 1];
    nr->n_nav = numel_in(nr->k, 0);
    if (numel_in(nr->k, 1) != ls->se.n_channels || numel_in(nr->k, 2) != ls->se.n_channels || nv->raw_start + ls->se.n_channels > nr->n_nav ||
        nv->record_start + nv->record_size > nr->n_nav || nv->record_size < 1 || nv->force_start + 2 > nr->n_nav) {
        PyErr_Format(PyExc_ValueError, "loop settings: the navigation filter's positions do not fit its vector of %zd "
                     "(%zd sensor channels, the filter takes %zd)", nr->n_nav, ls->se.n_channels, numel_in(nr->k, 1));
        return 0;
    }
    if (!(nr->nav = buffer_get(bs, onav, 1, nr->n_nav, "navigation")) ||
        !(nr->np = buffer_get(bs, onp, 0, numel_in(nr->k, 3), "navigation_parameters")))
        return 0;
    if (orec) {
        if (!(nr->rec = buffer_get(bs, orec, 1, 0, "rec_navigation"))) return 0;
        Py_ssize_t rows = buffer_last_len(bs) / nv->record_size;
        if (rows < *capacity) *capacity = rows;
    }
    return 1;
}

static PyObject *py_rollout(PyObject *self, PyObject *args, PyObject *kwargs) {
    PyObject *ovariant = NULL, *osettings = NULL, *op = NULL, *ox = NULL, *ohold = NULL, *odet = NULL, *on = NULL,
             *ostep0 = NULL, *orx = NULL, *ory = NULL, *orows = NULL, *ojet = NULL, *oenv = NULL, *oweights = NULL,
             *ooffset = NULL, *ostats = NULL, *ocounts = NULL, *ostarts = NULL, *oranges = NULL, *onav = NULL,
             *onp = NULL, *orecnav = NULL;
    Py_ssize_t record_every = (Py_ssize_t)1 << 62;
    int env_constant = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "|$OOOOOOOOnOOOOOpOOOOOOOOO:rollout", rollout_keywords,
                                     &ovariant, &osettings, &op, &ox, &ohold, &odet, &on, &ostep0, &record_every,
                                     &orx, &ory, &orows, &ojet, &oenv, &env_constant, &oweights, &ooffset, &ostats,
                                     &ocounts, &ostarts, &oranges, &onav, &onp, &orecnav))
        return NULL;
    PyObject *const given[8] = {ovariant, osettings, op, ox, ohold, odet, on, ostep0};
    if (!required("rollout", 8, given, (const char *const *)rollout_keywords)) return NULL;
    Py_ssize_t vi, n_steps, step0;
    if (!index_argument(ovariant, "variant", &vi) || !index_argument(on, "n_steps", &n_steps) ||
        !index_argument(ostep0, "step0", &step0))
        return NULL;
    orx = absent_if_none(orx);
    ory = absent_if_none(ory);
    ostats = absent_if_none(ostats);
    ocounts = absent_if_none(ocounts);
    ostarts = absent_if_none(ostarts);
    oranges = absent_if_none(oranges);
    onav = absent_if_none(onav);
    onp = absent_if_none(onp);
    orecnav = absent_if_none(orecnav);
    const variant *v = get_variant(vi < INT_MIN || vi > INT_MAX ? -1 : (int)vi);
    if (!v) return NULL;
    sizes sz = variant_sizes(v);
    if (n_steps < 0 || record_every < 1 || step0 < 0) {
        PyErr_SetString(PyExc_ValueError, "n_steps, step0 >= 0 and record_every >= 1 required");
        return NULL;
    }
    if ((orx == NULL) != (ory == NULL)) {
        PyErr_SetString(PyExc_TypeError, "rec_x and rec_y go together");
        return NULL;
    }
    const loop_bounds bounds = {sz.nx, sz.nexo, sz.nhold, sz.naux, sz.ncontrol};
    buffer_set bs = {.n = 0};
    exo_rows ex = {0};
    monitor mon = {NULL, NULL, NULL, 0, 0, -1, NULL, 0.0, {0, 0, 0, 0}, {0, 0, 0, 0}};
    loop_settings ls;
    double *x, *hold, *det, *rec_x = NULL, *rec_y = NULL;
    const double *p;
    Py_ssize_t capacity = 0;
    PyObject *ret = NULL;
    if (!settings_read(&bs, osettings, &bounds, &ls) || !(p = buffer_get(&bs, op, 0, sz.np, "p")) ||
        !(x = buffer_get(&bs, ox, 1, sz.nx, "x")) || !(hold = buffer_get(&bs, ohold, 1, sz.nhold, "hold")) ||
        !(det = buffer_get(&bs, odet, 1, 1, "det_prev")) ||
        !exo_open(&bs, &ex, orows, ojet, oenv, env_constant, oweights, ooffset, n_steps, sz.nexo) ||
        !monitor_open(&bs, ostats, ocounts, ostarts, oranges, sz.naux, &mon))
        goto done;
    if (orx) {
        if (!(rec_x = buffer_get(&bs, orx, 1, 0, "rec_x"))) goto done;
        Py_ssize_t cap_x = buffer_last_len(&bs) / sz.nx;
        if (!(rec_y = buffer_get(&bs, ory, 1, 0, "rec_y"))) goto done;
        Py_ssize_t cap_y = buffer_last_len(&bs) / sz.ny;
        capacity = cap_x < cap_y ? cap_x : cap_y;
    }
    nav_run nr;
    if (!navigation_open(&bs, &ls, onav, onp, orx ? orecnav : NULL, &capacity, &nr)) goto done;
    workspace ws;
    if (!workspace_alloc(v, nr.k, &ws)) {
        PyErr_NoMemory();
        goto done;
    }
    mon.acc = malloc(sizeof(double) * (size_t)(4 * sz.naux + 1));
    private_copy pc[4];
    double *const callers[4] = {x, hold, det, nr.nav};
    const Py_ssize_t lengths[4] = {sz.nx, sz.nhold, 1, nr.n_nav};
    int n_private = nr.k ? 4 : 3;
    if (!mon.acc) PyErr_NoMemory();
    if (mon.acc && private_open(pc, n_private, callers, lengths)) {
        rollout_result res;
        if (nr.k) nr.nav = pc[3].local;
        Py_BEGIN_ALLOW_THREADS
        res = rollout_loop(v, &sz, &ws, &ls, pc[0].local, &ex, p, pc[1].local, pc[2].local, n_steps, step0,
                           record_every, rec_x, rec_y, capacity, &mon, &nr);
        monitor_store(&mon);
        private_close(pc, n_private);
        Py_END_ALLOW_THREADS
        ret = Py_BuildValue("nin", res.steps_done, res.event, res.n_recorded);
    }
    free(mon.acc);
    workspace_free(&ws);
done:
    buffer_set_release(&bs);
    exo_close(&ex);
    return ret;
}

#include "_lanes_loop.h"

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
    {"rollout", (PyCFunction)(void (*)(void))py_rollout, METH_VARARGS | METH_KEYWORDS, rollout_doc},
    {"rollout_lanes", (PyCFunction)(void (*)(void))py_rollout_lanes, METH_VARARGS | METH_KEYWORDS, rollout_lanes_doc},
    {"lanes_variants", py_lanes_variants, METH_NOARGS, "Names of the variants with a lanes step (rollout_lanes)."},
    {"lanes_build", py_lanes_build, METH_VARARGS, lanes_build_doc},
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

PyMODINIT_FUNC PyInit__core(void) {
    lanes_use_avx2 = cpu_has_avx2();
    return PyModule_Create(&module);
}

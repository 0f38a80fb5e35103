/*
 * Runs in SIMD lanes (issue 26; docs/performance.md, "Runs in SIMD lanes"): rollout_lanes() advances up to
 * AUVSIM_LANES runs of one variant through the same RK4 steps, one run per lane of the variant's generated
 * lanes step (derivation/lanes_c.py: every lane gets the bits of the scalar step on its inputs), for runs
 * that keep their metrics only (no recorded rows, no navigation filter).  Everything else of a step is the
 * scalar loop's, lane by lane: the exogenous rows (exo_stage), the sensors' samples, the sampled hold (the
 * scalar control kernel), the event checks (rejected_step, theta_limit_reached) and the monitor.  The call
 * returns after the first step at which any lane's run ends (an event, or the end of its chunk), so that the
 * caller refills that lane; every lane's state, hold, det_prev and monitor are then written back.
 * Included by _core.c after its loop (it uses the variant table, the workspace and the monitor).
 */
#ifndef AUVSIM_LANES_LOOP_H
#define AUVSIM_LANES_LOOP_H

typedef void (*lanes_step_fn)(const auvsim_lanes *restrict, const auvsim_lanes *restrict,
                              const auvsim_lanes *restrict, const auvsim_lanes *restrict,
                              const auvsim_lanes *restrict, const auvsim_lanes *restrict,
                              const auvsim_lanes *restrict, auvsim_lanes *restrict, auvsim_lanes *restrict);

/* The lanes step of one variant, in both builds (avx2 NULL where not compiled). */
typedef struct {
    const char *name;
    lanes_step_fn generic, avx2;
} lanes_variant;

#if AUVSIM_HAVE_AVX2
#define LANES_ENTRY(v) {#v, auvsim_##v##_step_lanes_generic, auvsim_##v##_step_lanes_avx2},
#else
#define LANES_ENTRY(v) {#v, auvsim_##v##_step_lanes_generic, NULL},
#endif
static const lanes_variant LANES_VARIANTS[] = {AUVSIM_LANES_VARIANTS(LANES_ENTRY)};
#define N_LANES_VARIANTS ((int)(sizeof(LANES_VARIANTS) / sizeof(LANES_VARIANTS[0])))

/* The build the loop calls: 1 AVX2, 0 the baseline (set at import and by lanes_build(), under the GIL). */
static int lanes_use_avx2 = 0;

static const lanes_variant *lanes_of(const char *name) {
    for (int i = 0; i < N_LANES_VARIANTS; i++)
        if (strcmp(LANES_VARIANTS[i].name, name) == 0) return &LANES_VARIANTS[i];
    return NULL;
}

/* One run in a lane: the caller's buffers, its settings, rows and monitor, and its own copies of the state,
 * the hold and det_prev (written back at the end of the call). */
typedef struct {
    buffer_set bs;
    loop_settings ls;
    exo_rows ex;
    monitor mon;
    const double *p;
    double *x_caller, *hold_caller, *det_caller;
    double *x, *hold, *x_next, *aux, det;
    Py_ssize_t n_steps, step0, start, segment, done;
    int event;
} lane_run;

/* The step's inputs and outputs, interleaved (entry j of lane l at [j * AUVSIM_LANES + l]). */
typedef struct {
    double *x, *e[3], *p, *hold, *h, *x_next, *aux;
    void *block;
} lane_vectors;

static int lane_vectors_alloc(lane_vectors *lv, const sizes *sz) {
    Py_ssize_t n[10] = {sz->nx, sz->nexo, sz->nexo, sz->nexo, sz->np, sz->nhold, 1, sz->nx, sz->naux, 0}, total = 0;
    for (int i = 0; i < 9; i++) total += (n[i] + 1) * AUVSIM_LANES;
    lv->block = malloc(sizeof(double) * (size_t)(total + 8));
    if (!lv->block) return 0;
    memset(lv->block, 0, sizeof(double) * (size_t)(total + 8));
    double *at = (double *)(((uintptr_t)lv->block + 63) & ~(uintptr_t)63);
    double **slot[9] = {&lv->x, &lv->e[0], &lv->e[1], &lv->e[2], &lv->p, &lv->hold, &lv->h, &lv->x_next, &lv->aux};
    for (int i = 0; i < 9; i++) {
        *slot[i] = at;
        /* each vector starts on a multiple of AUVSIM_LANES doubles (32 bytes) */
        at += (n[i] + 1) * AUVSIM_LANES;
    }
    return 1;
}

static void gather(double *dst, const double *src, Py_ssize_t n, int lane) {
    for (Py_ssize_t j = 0; j < n; j++) dst[j * AUVSIM_LANES + lane] = src[j];
}

static void scatter(double *dst, const double *src, Py_ssize_t n, int lane) {
    for (Py_ssize_t j = 0; j < n; j++) dst[j] = src[j * AUVSIM_LANES + lane];
}

/* The part of a step before the kernel, for one lane at chunk step i: its rows, the sensors' samples and
 * the sampled hold, as the scalar loop does them, then the lane's inputs into the vectors (the first stage's
 * row from `first_row` on: after a step, it is the last stage's row of that step, already in place). */
static void lane_prepare(const variant *v, const sizes *sz, workspace *ws, lane_run *r, lane_vectors *lv, int l,
                         Py_ssize_t i, int first_row) {
    const double *e[3];
    exo_stage(&r->ex, i, e);
    Py_ssize_t global = r->step0 + i;
    sample_sensors(&r->ls.se, global, e[0], r->x, r->hold + r->ls.se.meas_start, NULL);
    sample_hold(v, &r->ls.sm, ws, global, r->x, e[0], r->p, r->hold);
    gather(lv->x, r->x, sz->nx, l);
    for (int k = first_row; k < 3; k++) gather(lv->e[k], e[k], sz->nexo, l);
    gather(lv->hold, r->hold, sz->nhold, l);
}

/* The part of a step after the kernel, for one lane: 1 where its run ends at this step. */
static int lane_finish(const sizes *sz, lane_run *r, const lane_vectors *lv, int l, Py_ssize_t i) {
    scatter(r->x_next, lv->x_next, sz->nx, l);
    scatter(r->aux, lv->aux, sz->naux, l);
    const checks *ck = &r->ls.ck;
    r->event = rejected_step(ck, r->aux[ck->det_index], &r->det, r->x_next, sz->nx);
    if (r->event != EV_NONE) return 1;
    monitor_add(&r->mon, &r->segment, r->step0 + i, r->aux);
    memcpy(r->x, r->x_next, sizeof(double) * (size_t)sz->nx);
    r->done++;
    if (theta_limit_reached(ck, r->x)) {
        r->event = EV_THETA;
        return 1;
    }
    return i + 1 == r->n_steps;
}

/* Advance the n runs in lockstep until one ends; lanes n .. AUVSIM_LANES - 1 repeat lane 0's first inputs
 * (computed, never read). */
static void lanes_loop(const variant *v, lanes_step_fn step, const sizes *sz, workspace *ws, lane_run *runs, int n,
                       lane_vectors *lv) {
    for (int l = 0; l < n; l++) {
        gather(lv->p, runs[l].p, sz->np, l);
        lv->h[l] = runs[l].ls.h;
    }
    for (Py_ssize_t k = 0;; k++) {
        if (k > 0) { /* every lane's step k starts at the time its step k - 1 ended: the same row */
            double *last = lv->e[2];
            lv->e[2] = lv->e[0];
            lv->e[0] = last;
        }
        for (int l = 0; l < n; l++) lane_prepare(v, sz, ws, &runs[l], lv, l, runs[l].start + k, k > 0);
        if (k == 0)
            for (int l = n; l < AUVSIM_LANES; l++) {
                double *vectors[7] = {lv->x, lv->e[0], lv->e[1], lv->e[2], lv->p, lv->hold, lv->h};
                const Py_ssize_t counts[7] = {sz->nx, sz->nexo, sz->nexo, sz->nexo, sz->np, sz->nhold, 1};
                for (int m = 0; m < 7; m++)
                    for (Py_ssize_t j = 0; j < counts[m]; j++)
                        vectors[m][j * AUVSIM_LANES + l] = vectors[m][j * AUVSIM_LANES];
            }
        step((const auvsim_lanes *)lv->x, (const auvsim_lanes *)lv->e[0], (const auvsim_lanes *)lv->e[1],
             (const auvsim_lanes *)lv->e[2], (const auvsim_lanes *)lv->p, (const auvsim_lanes *)lv->hold,
             (const auvsim_lanes *)lv->h, (auvsim_lanes *)lv->x_next, (auvsim_lanes *)lv->aux);
        int ended = 0;
        for (int l = 0; l < n; l++) ended |= lane_finish(sz, &runs[l], lv, l, runs[l].start + k);
        if (ended) return;
    }
}

/* An item of a lane's mapping (borrowed; NULL if absent or None). */
static PyObject *lane_item(PyObject *lane, const char *key) {
    PyObject *o = PyDict_GetItemString(lane, key);
    return o == Py_None ? NULL : o;
}

static const char *const LANE_KEYS[] = {"settings", "p", "x", "hold", "det_prev", "n_steps", "step0", "start",
                                        "rows", "jet", "env", "env_constant", "blend_weights", "blend_offset",
                                        "monitor_stats", "monitor_counts", "monitor_starts", "monitor_ranges", NULL};

/* One lane's run from its mapping (the keys of LANE_KEYS; the buffers go into the run's own set). */
static int lane_open(PyObject *lane, int l, const sizes *sz, lane_run *r) {
    if (!PyDict_Check(lane)) {
        PyErr_Format(PyExc_TypeError, "lanes[%d]: expected a dict of the run's loop arguments", l);
        return 0;
    }
    PyObject *key, *value;
    Py_ssize_t pos = 0;
    while (PyDict_Next(lane, &pos, &key, &value)) {
        const char *name = PyUnicode_Check(key) ? PyUnicode_AsUTF8(key) : NULL;
        int known = 0;
        for (int k = 0; name && LANE_KEYS[k]; k++) known |= strcmp(name, LANE_KEYS[k]) == 0;
        if (!known) {
            PyErr_Format(PyExc_TypeError, "lanes[%d]: unexpected key %R", l, key);
            return 0;
        }
    }
    const char *need[7] = {"settings", "p", "x", "hold", "det_prev", "n_steps", "step0"};
    for (int k = 0; k < 7; k++)
        if (!lane_item(lane, need[k])) {
            PyErr_Format(PyExc_TypeError, "lanes[%d]: missing key '%s'", l, need[k]);
            return 0;
        }
    r->start = 0;
    PyObject *ostart = lane_item(lane, "start"), *oconst = lane_item(lane, "env_constant");
    if (!index_argument(lane_item(lane, "n_steps"), "n_steps", &r->n_steps) ||
        !index_argument(lane_item(lane, "step0"), "step0", &r->step0) ||
        (ostart && !index_argument(ostart, "start", &r->start)))
        return 0;
    if (r->step0 < 0 || r->start < 0 || r->start >= r->n_steps) {
        PyErr_Format(PyExc_ValueError, "lanes[%d]: step0 >= 0 and 0 <= start < n_steps required (step0 %zd, "
                     "start %zd, n_steps %zd)", l, r->step0, r->start, r->n_steps);
        return 0;
    }
    int env_constant = oconst ? PyObject_IsTrue(oconst) : 0;
    if (env_constant < 0) return 0;
    const loop_bounds bounds = {sz->nx, sz->nexo, sz->nhold, sz->naux, sz->ncontrol};
    if (!settings_read(&r->bs, lane_item(lane, "settings"), &bounds, &r->ls)) return 0;
    if (r->ls.nv.filter != 0) {
        PyErr_Format(PyExc_ValueError, "lanes[%d]: a run with a navigation filter does not run in lanes", l);
        return 0;
    }
    if (!(r->p = buffer_get(&r->bs, lane_item(lane, "p"), 0, sz->np, "p")) ||
        !(r->x_caller = buffer_get(&r->bs, lane_item(lane, "x"), 1, sz->nx, "x")) ||
        !(r->hold_caller = buffer_get(&r->bs, lane_item(lane, "hold"), 1, sz->nhold, "hold")) ||
        !(r->det_caller = buffer_get(&r->bs, lane_item(lane, "det_prev"), 1, 1, "det_prev")) ||
        !exo_open(&r->bs, &r->ex, lane_item(lane, "rows"), lane_item(lane, "jet"), lane_item(lane, "env"),
                  env_constant, lane_item(lane, "blend_weights"), lane_item(lane, "blend_offset"), r->n_steps,
                  sz->nexo) ||
        !monitor_open(&r->bs, lane_item(lane, "monitor_stats"), lane_item(lane, "monitor_counts"),
                      lane_item(lane, "monitor_starts"), lane_item(lane, "monitor_ranges"), sz->naux, &r->mon))
        return 0;
    Py_ssize_t n = sz->nx + sz->nhold + sz->nx + sz->naux + 4 * sz->naux + 5;
    r->x = malloc(sizeof(double) * (size_t)n);
    if (!r->x) {
        PyErr_NoMemory();
        return 0;
    }
    r->hold = r->x + sz->nx;
    r->x_next = r->hold + sz->nhold;
    r->aux = r->x_next + sz->nx;
    r->mon.acc = r->aux + sz->naux;
    memcpy(r->x, r->x_caller, sizeof(double) * (size_t)sz->nx);
    memcpy(r->hold, r->hold_caller, sizeof(double) * (size_t)sz->nhold);
    r->det = *r->det_caller;
    return 1;
}

static void lane_close(lane_run *r) {
    buffer_set_release(&r->bs);
    exo_close(&r->ex);
    free(r->x);
    r->x = NULL;
}

PyDoc_STRVAR(rollout_lanes_doc,
"rollout_lanes(*, variant, lanes)\n"
"--\n\n"
"Advance up to lanes() runs of one variant together, one per SIMD lane of its lanes step, with the GIL\n"
"released, until the first step at which any run ends (an event or the end of its chunk); metrics only\n"
"(nothing recorded, no navigation filter).\n\n"
"lanes: a sequence of 1 .. lanes() dicts, one per run, with rollout()'s keyword arguments settings, p, x,\n"
"hold, det_prev, n_steps, step0, the exogenous rows (rows=, or jet= and env= with env_constant,\n"
"blend_weights, blend_offset) and the monitor (monitor_stats, monitor_counts, monitor_starts,\n"
"monitor_ranges), and start: the step of the chunk to begin at (0 .. n_steps - 1; default 0). x, hold,\n"
"det_prev and the monitor are updated in place, as rollout() would have updated them over the same steps.\n"
"Returns a list of (steps_done, event_code) per lane: the steps done in this call.");

static PyObject *py_rollout_lanes(PyObject *self, PyObject *args, PyObject *kwargs) {
    static char *keywords[] = {"variant", "lanes", NULL};
    PyObject *ovariant = NULL, *olanes = NULL;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "|$OO:rollout_lanes", keywords, &ovariant, &olanes)) return NULL;
    PyObject *const given[2] = {ovariant, olanes};
    if (!required("rollout_lanes", 2, given, (const char *const *)keywords)) return NULL;
    Py_ssize_t vi;
    if (!index_argument(ovariant, "variant", &vi)) return NULL;
    const variant *v = get_variant(vi < INT_MIN || vi > INT_MAX ? -1 : (int)vi);
    if (!v) return NULL;
    const lanes_variant *lanes = lanes_of(v->name);
    if (!lanes) {
        PyErr_Format(PyExc_ValueError, "variant %s has no lanes step (lanes_variants())", v->name);
        return NULL;
    }
    PyObject *seq = PySequence_Fast(olanes, "lanes must be a sequence of dicts");
    if (!seq) return NULL;
    Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
    if (n < 1 || n > AUVSIM_LANES) {
        PyErr_Format(PyExc_ValueError, "lanes: 1 to %d runs, got %zd", AUVSIM_LANES, n);
        Py_DECREF(seq);
        return NULL;
    }
    sizes sz = variant_sizes(v);
    lane_run runs[AUVSIM_LANES];
    memset(runs, 0, sizeof(runs));
    lane_vectors lv = {0};
    workspace ws;
    int have_ws = 0, ok = 1;
    PyObject *ret = NULL;
    for (int l = 0; l < n && ok; l++) {
        runs[l].mon.loaded = -1;
        ok = lane_open(PySequence_Fast_GET_ITEM(seq, l), l, &sz, &runs[l]);
    }
    if (ok && !(have_ws = workspace_alloc(v, NULL, &ws))) ok = 0;
    if (ok && !lane_vectors_alloc(&lv, &sz)) ok = 0;
    if (!ok && !PyErr_Occurred()) PyErr_NoMemory();
    if (ok) {
        lanes_step_fn step = lanes_use_avx2 && lanes->avx2 ? lanes->avx2 : lanes->generic;
        Py_BEGIN_ALLOW_THREADS
        lanes_loop(v, step, &sz, &ws, runs, (int)n, &lv);
        for (int l = 0; l < n; l++) {
            lane_run *r = &runs[l];
            monitor_store(&r->mon);
            memcpy(r->x_caller, r->x, sizeof(double) * (size_t)sz.nx);
            memcpy(r->hold_caller, r->hold, sizeof(double) * (size_t)sz.nhold);
            *r->det_caller = r->det;
        }
        Py_END_ALLOW_THREADS
        ret = PyList_New(n);
        for (int l = 0; ret && l < n; l++) {
            PyObject *item = Py_BuildValue("ni", runs[l].done, runs[l].event);
            if (!item) Py_CLEAR(ret);
            else PyList_SET_ITEM(ret, l, item);
        }
    }
    for (int l = 0; l < n; l++) lane_close(&runs[l]);
    if (have_ws) workspace_free(&ws);
    free(lv.block);
    Py_DECREF(seq);
    return ret;
}

static PyObject *py_lanes_variants(PyObject *self, PyObject *noargs) {
    PyObject *names = PyTuple_New(N_LANES_VARIANTS);
    if (!names) return NULL;
    for (int i = 0; i < N_LANES_VARIANTS; i++) PyTuple_SET_ITEM(names, i, PyUnicode_FromString(LANES_VARIANTS[i].name));
    return names;
}

PyDoc_STRVAR(lanes_build_doc,
"lanes_build(build=None)\n"
"--\n\n"
"The build of the lanes steps that rollout_lanes calls (\"avx2\" where the CPU has it, else \"generic\");\n"
"with an argument, choose it (for tests; both give the same numbers) and return the previous one.");

static PyObject *py_lanes_build(PyObject *self, PyObject *args) { return choose_build(args, &lanes_use_avx2, "lanes"); }

#endif

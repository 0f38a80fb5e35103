/*
 * auvsim.tune._sensitivity: the C loop over the generated sensitivity kernels (derivation/sensitivity.py).
 *
 * sens_rollout() advances the augmented state xa = (x, running costs) and its forward
 * sensitivities Sa = d xa / d theta (any number of directions, column-major) through many RK4
 * steps in one call with the GIL released: at each step one nominal kernel, then one tangent
 * kernel per AUVSIM_SENS_LANES directions (derivation/tangent_c.py), reproducing the discrete logic of
 * auvsim/core/_core.c's rollout: the zero-order hold of the command at sampling instants (with the
 * sensitivity of the held command), and the same event checks (auvsim/core/_loop_common.h).  Several
 * Python threads may call it at once on different direction groups (each with its own buffers).
 * Every position in a vector comes in the run's loop settings (named entries, generated/auvsim_loop.h),
 * built from the manifest: this file holds no layout; every argument of the loops is a keyword argument.
 * evaluate() and evaluate_tangent() call one generated kernel once (the tests hold them against CasADi).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "auvsim_sensitivity_registry.h"
#include "_loop_common.h"

/* The CasADi kinds, in the order of derivation.sensitivity.SENSITIVITY_KINDS, and the tangent kinds,
 * in the order of TANGENT_KINDS. */
enum { K_SENS_NOMINAL, K_CONTROL_NOMINAL, K_AUG_STEP, K_ADJ_STEP, K_ADJ_CONTROL, N_KINDS };
enum { T_SENS, T_CONTROL, N_TANGENTS };

#define LANES AUVSIM_SENS_LANES
typedef auvsim_lanes lanes;
typedef void (*tangent_fn)(const double *restrict, const lanes *const *restrict, lanes *const *restrict);

/* One tangent kernel: its builds (avx2 NULL where not compiled) and the partials it reads. */
typedef struct {
    tangent_fn generic, avx2;
    Py_ssize_t partials;
} tangent;

#if AUVSIM_HAVE_AVX2
#define TANGENT(v, kind) {auvsim_##v##_##kind##_generic, auvsim_##v##_##kind##_avx2, auvsim_##v##_##kind##_partials}
#else
#define TANGENT(v, kind) {auvsim_##v##_##kind##_generic, NULL, auvsim_##v##_##kind##_partials}
#endif

typedef struct {
    const char *name;
    kernel k[N_KINDS];
    tangent t[N_TANGENTS];
} variant;

#define VARIANT_ENTRY(v)                                                                                    \
    {#v,                                                                                                    \
     {KERNEL(v, sens_nominal), KERNEL(v, control_nominal), KERNEL(v, aug_step), KERNEL(v, adj_step),         \
      KERNEL(v, adj_control)},                                                                              \
     {TANGENT(v, sens_tangent), TANGENT(v, control_tangent)}},

static const variant VARIANTS[] = {AUVSIM_SENSITIVITY_VARIANTS(VARIANT_ENTRY)};
#define N_VARIANTS ((int)(sizeof(VARIANTS) / sizeof(VARIANTS[0])))

/* The build of the tangent kernels the loops call: 1 AVX2, 0 the baseline.  Set at import
 * (PyInit) and by tangent_build(), both under the GIL; a loop reads it before releasing the GIL. */
static int use_avx2 = 0;

static tangent_fn tangent_build(const tangent *t) { return use_avx2 && t->avx2 ? t->avx2 : t->generic; }

/* Sizes of one variant, from its kernels' sparsities; nd (directions) and nb (vectors of lanes)
 * are the call's. */
typedef struct {
    Py_ssize_t nxa, nx, nexo, np, nhold, naux, ncontrol, ncp, nd, nb;
} sizes;

static sizes variant_sizes(const variant *v) {
    const kernel *st = &v->k[K_AUG_STEP], *ct = &v->k[K_CONTROL_NOMINAL];
    sizes s;
    s.nxa = sparsity_numel(st->sparsity_in(0));
    s.nexo = sparsity_numel(st->sparsity_in(1));
    s.np = sparsity_numel(st->sparsity_in(4));
    s.nhold = sparsity_numel(st->sparsity_in(5));
    s.ncp = sparsity_numel(st->sparsity_in(7));
    s.naux = sparsity_numel(st->sparsity_out(1));
    s.nx = sparsity_numel(ct->sparsity_in(0));
    s.ncontrol = sparsity_numel(ct->sparsity_out(0));
    s.nd = 0;
    s.nb = 0;
    return s;
}

#include "_sensitivity_loops.h"

static const variant *get_variant(int index) {
    if (index < 0 || index >= N_VARIANTS) {
        PyErr_Format(PyExc_IndexError, "sensitivity variant index %d out of range [0, %d)", index, N_VARIANTS);
        return NULL;
    }
    return &VARIANTS[index];
}

/* The arguments every loop entry point takes: variant, settings, p, cost_params, n_steps, step0 and the
 * exogenous rows (rows=, or jet=, env=, env_constant=, blend_weights=, blend_offset=); and the kept steps
 * traj, held, prior of the adjoint's passes. */
typedef struct {
    const variant *v;
    sizes sz;
    loop_settings ls;
    const double *p, *cp;
    Py_ssize_t n_steps, step0;
    exo_rows ex;
    double *traj, *held, *prior;
    buffer_set bs;
} call;

#define CALL_KEYWORDS "variant", "settings", "p", "cost_params", "n_steps", "step0", "rows", "jet", "env", \
                      "env_constant", "blend_weights", "blend_offset"
#define CALL_FORMAT "OOOOOOOOOpOO"
typedef struct {
    PyObject *variant, *settings, *p, *cp, *n_steps, *step0, *rows, *jet, *env;
    int env_constant;
    PyObject *weights, *offset;
} call_objects;
#define CALL_TARGETS(o) &(o).variant, &(o).settings, &(o).p, &(o).cp, &(o).n_steps, &(o).step0, &(o).rows, \
                        &(o).jet, &(o).env, &(o).env_constant, &(o).weights, &(o).offset

/* Open a call's common arguments (and, with kept >= 0, the kept steps, writable if kept); 0 with an
 * exception set on failure (the caller still calls call_close). */
static int call_open(call *c, const char *function, const call_objects *o, PyObject *otraj, PyObject *oheld,
                     PyObject *oprior, int kept) {
    memset(c, 0, sizeof(*c));
    c->bs.n = 0;
    PyObject *const given[6] = {o->variant, o->settings, o->p, o->cp, o->n_steps, o->step0};
    static const char *const names[6] = {"variant", "settings", "p", "cost_params", "n_steps", "step0"};
    if (!required(function, 6, given, names)) return 0;
    Py_ssize_t vi;
    if (!index_argument(o->variant, "variant", &vi) || !index_argument(o->n_steps, "n_steps", &c->n_steps) ||
        !index_argument(o->step0, "step0", &c->step0) ||
        !(c->v = get_variant(vi < INT_MIN || vi > INT_MAX ? -1 : (int)vi)))
        return 0;
    if (c->n_steps < 0 || c->step0 < 0) {
        PyErr_SetString(PyExc_ValueError, "n_steps and step0 must be >= 0");
        return 0;
    }
    c->sz = variant_sizes(c->v);
    Py_ssize_t widest = c->sz.nxa > c->sz.nhold ? c->sz.nxa : c->sz.nhold;
    if (!steps_fit(c->n_steps, widest > c->sz.nexo ? widest : c->sz.nexo, function)) return 0;
    const loop_bounds bounds = {c->sz.nx, c->sz.nexo, c->sz.nhold, c->sz.naux, c->sz.ncontrol};
    if (!settings_read(&c->bs, o->settings, &bounds, &c->ls) ||
        !(c->p = buffer_get(&c->bs, o->p, 0, c->sz.np, "p")) ||
        !(c->cp = buffer_get(&c->bs, o->cp, 0, c->sz.ncp, "cost_params")) ||
        !exo_open(&c->bs, &c->ex, o->rows, o->jet, o->env, o->env_constant, o->weights, o->offset, c->n_steps,
                  c->sz.nexo))
        return 0;
    if (c->ls.se.n_channels != 0) {  /* the sensitivity loops have no sensors (their variants see the true state) */
        PyErr_Format(PyExc_ValueError, "%s: the loop settings have %zd sensor channels; the sensitivity loops have none",
                     function, c->ls.se.n_channels);
        return 0;
    }
    if (kept >= 0) {
        PyObject *const steps[3] = {otraj, oheld, oprior};
        static const char *const step_names[3] = {"traj", "held", "prior"};
        if (!required(function, 3, steps, step_names) ||
            !(c->traj = buffer_get(&c->bs, otraj, kept, c->n_steps * c->sz.nxa, "traj")) ||
            !(c->held = buffer_get(&c->bs, oheld, kept, c->n_steps * c->sz.nhold, "held")) ||
            !(c->prior = buffer_get(&c->bs, oprior, kept, c->n_steps * c->sz.nhold, "prior")))
            return 0;
    }
    return 1;
}

static void call_close(call *c) {
    buffer_set_release(&c->bs);
    exo_close(&c->ex);
}

PyDoc_STRVAR(sens_rollout_doc,
"sens_rollout(*, variant, directions, settings, p, cost_params, xa, Sa, hold, Shold, dp, det_prev, n_steps,\n"
"             step0, rows=None, jet=None, env=None, env_constant=False, blend_weights=None, blend_offset=None)\n"
"--\n\n"
"Advance up to n_steps RK4 steps of the augmented state and its sensitivities, GIL released (keyword\n"
"arguments only). xa (nxa,), Sa (nxa*D, column-major, D = directions), hold (nhold,), Shold (nhold*D)\n"
"and det_prev (1,) are updated in place; dp (np*D) holds the parameter seeds. settings and the\n"
"exogenous rows are auvsim.core._core.rollout's. Returns (steps_done, event_code).");

static char *sens_rollout_keywords[] = {CALL_KEYWORDS, "directions", "xa", "Sa", "hold", "Shold", "dp", "det_prev", NULL};

static PyObject *py_sens_rollout(PyObject *self, PyObject *args, PyObject *kwargs) {
    call_objects o = {0};
    PyObject *odirections = NULL, *oxa = NULL, *oSa = NULL, *ohold = NULL, *oShold = NULL, *odp = NULL, *odet = NULL;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "|$" CALL_FORMAT "OOOOOOO:sens_rollout", sens_rollout_keywords,
                                     CALL_TARGETS(o), &odirections, &oxa, &oSa, &ohold, &oShold, &odp, &odet))
        return NULL;
    call c;
    PyObject *ret = NULL;
    PyObject *const given[7] = {odirections, oxa, oSa, ohold, oShold, odp, odet};
    static const char *const names[7] = {"directions", "xa", "Sa", "hold", "Shold", "dp", "det_prev"};
    if (!call_open(&c, "sens_rollout", &o, NULL, NULL, NULL, -1) || !required("sens_rollout", 7, given, names))
        goto done;
    Py_ssize_t nd;
    if (!index_argument(odirections, "directions", &nd)) goto done;
    if (nd < 1) {
        PyErr_SetString(PyExc_ValueError, "directions must be >= 1");
        goto done;
    }
    sizes *sz = &c.sz;
    sz->nd = nd;
    sz->nb = (nd + LANES - 1) / LANES;
    double *xa, *Sa, *hold, *Shold, *dp, *det;
    if (!(xa = buffer_get(&c.bs, oxa, 1, sz->nxa, "xa")) || !(Sa = buffer_get(&c.bs, oSa, 1, sz->nxa * nd, "Sa")) ||
        !(hold = buffer_get(&c.bs, ohold, 1, sz->nhold, "hold")) ||
        !(Shold = buffer_get(&c.bs, oShold, 1, sz->nhold * nd, "Shold")) ||
        !(dp = buffer_get(&c.bs, odp, 0, sz->np * nd, "dp")) || !(det = buffer_get(&c.bs, odet, 1, 1, "det_prev")))
        goto done;
    workspace ws;
    if (!workspace_alloc(c.v, &ws, sz->nb)) {
        PyErr_NoMemory();
        goto done;
    }
    to_lanes(ws.Sa.v, Sa, sz->nxa, nd, sz->nb);
    to_lanes(ws.Shold.v, Shold, sz->nhold, nd, sz->nb);
    to_lanes(ws.dp.v, dp, sz->np, nd, sz->nb);
    /* the small buffers the loop writes at every step: xa, hold, det_prev */
    private_copy pc[3];
    double *const callers[3] = {xa, hold, det};
    const Py_ssize_t lengths[3] = {sz->nxa, sz->nhold, 1};
    if (private_open(pc, 3, callers, lengths)) {
        const tangent_fn step_tangent = tangent_build(&c.v->t[T_SENS]);
        const tangent_fn control_tangent = tangent_build(&c.v->t[T_CONTROL]);
        result res;
        Py_BEGIN_ALLOW_THREADS
        res = sens_loop(c.v, sz, &ws, &c.ls, pc[0].local, &c.ex, c.p, pc[1].local, c.cp, pc[2].local, c.n_steps,
                        c.step0, step_tangent, control_tangent);
        private_close(pc, 3);
        from_lanes(Sa, ws.Sa.v, sz->nxa, nd);
        from_lanes(Shold, ws.Shold.v, sz->nhold, nd);
        Py_END_ALLOW_THREADS
        ret = Py_BuildValue("ni", res.steps_done, res.event);
    }
    workspace_free(&ws);
done:
    call_close(&c);
    return ret;
}

PyDoc_STRVAR(aug_rollout_doc,
"aug_rollout(*, variant, settings, p, cost_params, xa, hold, det_prev, n_steps, step0, traj, held, prior,\n"
"            rows=None, jet=None, env=None, env_constant=False, blend_weights=None, blend_offset=None)\n"
"--\n\n"
"The adjoint's forward pass: advance the augmented state xa (no sensitivities) up to n_steps\n"
"steps, GIL released, keeping for each step i the state it starts from (traj[i], nxa), the hold\n"
"it uses (held[i]) and the hold before its sampling (prior[i]). xa, hold, det_prev are updated\n"
"in place; settings and the exogenous rows as for sens_rollout. Returns (steps_done, event_code).");

static char *aug_rollout_keywords[] = {CALL_KEYWORDS, "xa", "hold", "det_prev", "traj", "held", "prior", NULL};

static PyObject *py_aug_rollout(PyObject *self, PyObject *args, PyObject *kwargs) {
    call_objects o = {0};
    PyObject *oxa = NULL, *ohold = NULL, *odet = NULL, *otraj = NULL, *oheld = NULL, *oprior = NULL;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "|$" CALL_FORMAT "OOOOOO:aug_rollout", aug_rollout_keywords,
                                     CALL_TARGETS(o), &oxa, &ohold, &odet, &otraj, &oheld, &oprior))
        return NULL;
    call c;
    PyObject *ret = NULL;
    PyObject *const given[3] = {oxa, ohold, odet};
    static const char *const names[3] = {"xa", "hold", "det_prev"};
    double *xa, *hold, *det;
    if (!call_open(&c, "aug_rollout", &o, otraj, oheld, oprior, 1) || !required("aug_rollout", 3, given, names) ||
        !(xa = buffer_get(&c.bs, oxa, 1, c.sz.nxa, "xa")) || !(hold = buffer_get(&c.bs, ohold, 1, c.sz.nhold, "hold")) ||
        !(det = buffer_get(&c.bs, odet, 1, 1, "det_prev")))
        goto done;
    workspace ws;
    if (!workspace_alloc(c.v, &ws, 0)) {
        PyErr_NoMemory();
        goto done;
    }
    result res;
    Py_BEGIN_ALLOW_THREADS
    res = aug_loop(c.v, &c.sz, &ws, &c.ls, xa, &c.ex, c.p, hold, c.cp, det, c.n_steps, c.step0, c.traj, c.held,
                   c.prior);
    Py_END_ALLOW_THREADS
    workspace_free(&ws);
    ret = Py_BuildValue("ni", res.steps_done, res.event);
done:
    call_close(&c);
    return ret;
}

PyDoc_STRVAR(adj_sweep_doc,
"adj_sweep(*, variant, settings, p, cost_params, lam_xa, lam_hold, grad_p, n_steps, step0, traj, held, prior,\n"
"          rows=None, jet=None, env=None, env_constant=False, blend_weights=None, blend_offset=None)\n"
"--\n\n"
"The adjoint's backward pass over n_steps kept steps (aug_rollout's traj, held, prior), last to\n"
"first, GIL released. lam_xa (nxa) enters as dJ/dxa after the last step and leaves as dJ/dxa\n"
"before the first; lam_hold (nhold) likewise for the hold; grad_p (np) accumulates dJ/dp.");

static char *adj_sweep_keywords[] = {CALL_KEYWORDS, "lam_xa", "lam_hold", "grad_p", "traj", "held", "prior", NULL};

static PyObject *py_adj_sweep(PyObject *self, PyObject *args, PyObject *kwargs) {
    call_objects o = {0};
    PyObject *olam = NULL, *olamh = NULL, *ograd = NULL, *otraj = NULL, *oheld = NULL, *oprior = NULL;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "|$" CALL_FORMAT "OOOOOO:adj_sweep", adj_sweep_keywords,
                                     CALL_TARGETS(o), &olam, &olamh, &ograd, &otraj, &oheld, &oprior))
        return NULL;
    call c;
    PyObject *ret = NULL;
    PyObject *const given[3] = {olam, olamh, ograd};
    static const char *const names[3] = {"lam_xa", "lam_hold", "grad_p"};
    double *lam, *lamh, *grad;
    if (!call_open(&c, "adj_sweep", &o, otraj, oheld, oprior, 0) || !required("adj_sweep", 3, given, names) ||
        !(lam = buffer_get(&c.bs, olam, 1, c.sz.nxa, "lam_xa")) ||
        !(lamh = buffer_get(&c.bs, olamh, 1, c.sz.nhold, "lam_hold")) ||
        !(grad = buffer_get(&c.bs, ograd, 1, c.sz.np, "grad_p")))
        goto done;
    workspace ws;
    if (!workspace_alloc(c.v, &ws, 0)) {
        PyErr_NoMemory();
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS
    adj_loop(c.v, &c.sz, &ws, &c.ls, lam, lamh, grad, &c.ex, c.p, c.cp, c.n_steps, c.step0, c.traj, c.held, c.prior);
    Py_END_ALLOW_THREADS
    workspace_free(&ws);
    Py_INCREF(Py_None);
    ret = Py_None;
done:
    call_close(&c);
    return ret;
}

PyDoc_STRVAR(evaluate_doc,
"evaluate(variant, kind, inputs, outputs)\n"
"--\n\n"
"Call one generated CasADi kernel once. kind: 0 sens_nominal, 1 control_nominal, 2 aug_step,\n"
"3 adj_step, 4 adj_control.\n"
"inputs and outputs are sequences of float64 buffers of the sensitivity manifest's sizes.");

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

PyDoc_STRVAR(evaluate_tangent_doc,
"evaluate_tangent(variant, kind, partials, seeds, outputs, build)\n"
"--\n\n"
"Call one tangent kernel once (kind: 0 sens_tangent, 1 control_tangent) in one build (\"generic\"\n"
"or \"avx2\"). partials: float64 (the nominal kernel's partials); seeds and outputs: sequences of\n"
"C-contiguous float64 buffers of (rows, LANES), lane l holding direction l.");

static PyObject *py_evaluate_tangent(PyObject *self, PyObject *args) {
    enum { MAX_SEEDS = 3, MAX_OUTS = 1 };
    int vi, kind;
    const char *build;
    PyObject *opart, *oseeds, *oouts;
    if (!PyArg_ParseTuple(args, "iiOOOs", &vi, &kind, &opart, &oseeds, &oouts, &build)) return NULL;
    const variant *v = get_variant(vi);
    if (!v) return NULL;
    if (kind < 0 || kind >= N_TANGENTS) {
        PyErr_Format(PyExc_IndexError, "tangent kind %d out of range [0, %d)", kind, N_TANGENTS);
        return NULL;
    }
    const tangent *t = &v->t[kind];
    tangent_fn fn = strcmp(build, "generic") == 0 ? t->generic : strcmp(build, "avx2") == 0 ? t->avx2 : NULL;
    if (!fn || (fn == t->avx2 && !cpu_has_avx2())) {
        PyErr_Format(PyExc_ValueError, "tangent build %s is not available here", build);
        return NULL;
    }
    sizes sz = variant_sizes(v);
    const Py_ssize_t seed_rows[2][MAX_SEEDS] = {{sz.nxa, sz.nhold, sz.np}, {sz.nx, sz.nhold, sz.np}};
    const Py_ssize_t out_rows[2] = {sz.nxa, sz.ncontrol};
    Py_buffer part, bs[MAX_SEEDS], bo[MAX_OUTS];
    int got_seeds = 0, got_outs = 0, got_part = 0;
    lanes_buffer ls[MAX_SEEDS], lo[MAX_OUTS];
    memset(ls, 0, sizeof ls);
    memset(lo, 0, sizeof lo);
    PyObject *ret = NULL;
    if (!PySequence_Check(oseeds) || PySequence_Size(oseeds) != MAX_SEEDS || !PySequence_Check(oouts) ||
        PySequence_Size(oouts) != MAX_OUTS) {
        PyErr_SetString(PyExc_ValueError, "seeds takes 3 buffers and outputs 1");
        return NULL;
    }
    if (!get_doubles(opart, &part, 0, t->partials, "partials")) goto done;
    got_part = 1;
    for (; got_seeds < MAX_SEEDS; got_seeds++) {
        PyObject *o = PySequence_GetItem(oseeds, got_seeds);
        int ok = o && get_doubles(o, &bs[got_seeds], 0, seed_rows[kind][got_seeds] * LANES, "seeds");
        Py_XDECREF(o);
        if (!ok) goto done;
    }
    for (; got_outs < MAX_OUTS; got_outs++) {
        PyObject *o = PySequence_GetItem(oouts, got_outs);
        int ok = o && get_doubles(o, &bo[got_outs], 1, out_rows[kind] * LANES, "outputs");
        Py_XDECREF(o);
        if (!ok) goto done;
    }
    {
        const lanes *seeds[MAX_SEEDS];
        lanes *outs[MAX_OUTS];
        for (int j = 0; j < MAX_SEEDS; j++) {
            if (!lanes_alloc(&ls[j], seed_rows[kind][j])) goto nomem;
            memcpy(ls[j].v, bs[j].buf, sizeof(lanes) * (size_t)seed_rows[kind][j]);
            seeds[j] = ls[j].v;
        }
        for (int j = 0; j < MAX_OUTS; j++) {
            if (!lanes_alloc(&lo[j], out_rows[kind])) goto nomem;
            outs[j] = lo[j].v;
        }
        fn(part.buf, seeds, outs);
        for (int j = 0; j < MAX_OUTS; j++) memcpy(bo[j].buf, lo[j].v, sizeof(lanes) * (size_t)out_rows[kind]);
        Py_INCREF(Py_None);
        ret = Py_None;
        goto done;
    }
nomem:
    PyErr_NoMemory();
done:
    for (int j = 0; j < MAX_SEEDS; j++) free(ls[j].raw);
    for (int j = 0; j < MAX_OUTS; j++) free(lo[j].raw);
    for (int j = 0; j < got_outs; j++) PyBuffer_Release(&bo[j]);
    for (int j = 0; j < got_seeds; j++) PyBuffer_Release(&bs[j]);
    if (got_part) PyBuffer_Release(&part);
    return ret;
}

PyDoc_STRVAR(tangent_build_doc,
"tangent_build(build=None)\n"
"--\n\n"
"The build of the tangent kernels that sens_rollout calls (\"avx2\" where the CPU has it, else\n"
"\"generic\"); with an argument, choose it (for tests; both give the same numbers) and return\n"
"the previous one.");

static PyObject *py_tangent_build(PyObject *self, PyObject *args) { return choose_build(args, &use_avx2, "tangent"); }

static PyObject *py_variants(PyObject *self, PyObject *noargs) {
    PyObject *names = PyTuple_New(N_VARIANTS);
    if (!names) return NULL;
    for (int i = 0; i < N_VARIANTS; i++) PyTuple_SET_ITEM(names, i, PyUnicode_FromString(VARIANTS[i].name));
    return names;
}

static PyObject *py_lanes(PyObject *self, PyObject *noargs) {
    return PyLong_FromLong(LANES);
}

static PyMethodDef methods[] = {
    {"sens_rollout", (PyCFunction)(void (*)(void))py_sens_rollout, METH_VARARGS | METH_KEYWORDS, sens_rollout_doc},
    {"aug_rollout", (PyCFunction)(void (*)(void))py_aug_rollout, METH_VARARGS | METH_KEYWORDS, aug_rollout_doc},
    {"adj_sweep", (PyCFunction)(void (*)(void))py_adj_sweep, METH_VARARGS | METH_KEYWORDS, adj_sweep_doc},
    {"evaluate", py_evaluate, METH_VARARGS, evaluate_doc},
    {"evaluate_tangent", py_evaluate_tangent, METH_VARARGS, evaluate_tangent_doc},
    {"tangent_build", py_tangent_build, METH_VARARGS, tangent_build_doc},
    {"variants", py_variants, METH_NOARGS, "Names of the variants with sensitivity kernels, in index order."},
    {"lanes", py_lanes, METH_NOARGS, "Directions per call of a tangent kernel (one vector of lanes)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_sensitivity",
    "Forward-sensitivity kernels of auvsim's closed loop (generated by CasADi; docs/tuning.md).", -1, methods,
};

PyMODINIT_FUNC PyInit__sensitivity(void) {
    use_avx2 = cpu_has_avx2();
    return PyModule_Create(&module);
}

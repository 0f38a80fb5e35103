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
 * Every position in a vector is passed in by the caller (from the manifest): this file holds no
 * layout.  evaluate() and evaluate_tangent() call one generated kernel once (the tests hold them
 * against CasADi).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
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

static int avx2_available(void) {
#if AUVSIM_HAVE_AVX2
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") ? 1 : 0;
#else
    return 0;
#endif
}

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

/* Vectors of lanes, aligned for them (malloc guarantees less than 32 bytes). */
typedef struct {
    void *raw;
    lanes *v;
} lanes_buffer;

static int lanes_alloc(lanes_buffer *b, Py_ssize_t n) {
    size_t align = sizeof(lanes);
    b->raw = malloc(sizeof(lanes) * (size_t)(n + 1) + align);
    if (!b->raw) return 0;
    b->v = (lanes *)(((uintptr_t)b->raw + align - 1) / align * align);
    memset(b->v, 0, sizeof(lanes) * (size_t)(n + 1));
    return 1;
}

/* Column-major (rows x nd) doubles to nb blocks of rows vectors (lane l of block b: direction
 * b * LANES + l; the lanes past nd hold 0), and back. */
static void to_lanes(lanes *dst, const double *src, Py_ssize_t rows, Py_ssize_t nd, Py_ssize_t nb) {
    double *out = (double *)dst;
    for (Py_ssize_t b = 0; b < nb; b++)
        for (Py_ssize_t i = 0; i < rows; i++)
            for (Py_ssize_t l = 0; l < LANES; l++) {
                Py_ssize_t d = b * LANES + l;
                out[(b * rows + i) * LANES + l] = d < nd ? src[d * rows + i] : 0.0;
            }
}

static void from_lanes(double *dst, const lanes *src, Py_ssize_t rows, Py_ssize_t nd) {
    const double *in = (const double *)src;
    for (Py_ssize_t d = 0; d < nd; d++)
        for (Py_ssize_t i = 0; i < rows; i++) dst[d * rows + i] = in[((d / LANES) * rows + i) * LANES + d % LANES];
}

typedef struct {
    const casadi_real **arg;
    casadi_real **res;
    casadi_int *iw;
    casadi_real *w;
    double *xa_next, *aux, *y, *partials;
    lanes_buffer Sa, Shold, dp, Sa_next, Sy; /* the forward loop's, nb blocks */
    double *lam_xa, *lam_hold, *lam_p, *mu, *lam_x; /* the adjoint sweep's */
} workspace;

static void workspace_free(workspace *ws) {
    free(ws->arg);
    free(ws->res);
    free(ws->iw);
    free(ws->w);
    free(ws->xa_next);
    free(ws->aux);
    free(ws->y);
    free(ws->partials);
    free(ws->Sa.raw);
    free(ws->Shold.raw);
    free(ws->dp.raw);
    free(ws->Sa_next.raw);
    free(ws->Sy.raw);
    free(ws->lam_xa);
    free(ws->lam_hold);
    free(ws->lam_p);
    free(ws->mu);
    free(ws->lam_x);
}

static double *doubles(Py_ssize_t n) { return malloc(sizeof(double) * (size_t)(n + 1)); }

/* The buffers of every kernel of v, and the tangent blocks of nb vectors of lanes. */
static int workspace_alloc(const variant *v, workspace *ws, Py_ssize_t nb) {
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
    Py_ssize_t n_partials = v->t[T_SENS].partials > v->t[T_CONTROL].partials ? v->t[T_SENS].partials
                                                                               : v->t[T_CONTROL].partials;
    memset(ws, 0, sizeof(*ws));
    ws->arg = malloc(sizeof(*ws->arg) * (size_t)(n_arg + 1));
    ws->res = malloc(sizeof(*ws->res) * (size_t)(n_res + 1));
    ws->iw = malloc(sizeof(*ws->iw) * (size_t)(n_iw + 1));
    ws->w = malloc(sizeof(*ws->w) * (size_t)(n_w + 1));
    ws->xa_next = doubles(s.nxa);
    ws->aux = doubles(s.naux);
    ws->y = doubles(s.ncontrol);
    ws->partials = doubles(n_partials);
    int lanes_ok = lanes_alloc(&ws->Sa, s.nxa * nb) && lanes_alloc(&ws->Shold, s.nhold * nb) &&
                   lanes_alloc(&ws->dp, s.np * nb) && lanes_alloc(&ws->Sa_next, s.nxa * nb) &&
                   lanes_alloc(&ws->Sy, s.ncontrol * nb);
    ws->lam_xa = doubles(s.nxa);
    ws->lam_hold = doubles(s.nhold);
    ws->lam_p = doubles(s.np);
    ws->mu = doubles(s.ncontrol);
    ws->lam_x = doubles(s.nx);
    if (ws->arg && ws->res && ws->iw && ws->w && ws->xa_next && ws->aux && ws->y && ws->partials && lanes_ok &&
        ws->lam_xa && ws->lam_hold && ws->lam_p && ws->mu && ws->lam_x)
        return 1;
    workspace_free(ws);
    return 0;
}

static int run_kernel(const kernel *k, workspace *ws) { return k->eval(ws->arg, ws->res, ws->iw, ws->w, 0); }

static const variant *get_variant(int index) {
    if (index < 0 || index >= N_VARIANTS) {
        PyErr_Format(PyExc_IndexError, "sensitivity variant index %d out of range [0, %d)", index, N_VARIANTS);
        return NULL;
    }
    return &VARIANTS[index];
}

typedef struct {
    Py_ssize_t steps_done;
    int event;
} result;

/*
 * Step i (global index step0 + i) takes (xa_i, Sa_i) to (xa_{i+1}, Sa_{i+1}) with the exogenous
 * rows 2i, 2i+1, 2i+2.  At a sampling instant (global % every == 0) the command and its
 * sensitivity are held: hold[tau] = y[applied], Shold[tau, :] = Sy[applied, :], the flag set to 1
 * (its sensitivity 0).  The checks are _core.c's rollout_loop's (_loop_common.h).  Sa, Shold and
 * dp are the workspace's nb blocks of vectors of lanes (to_lanes); Sx, the control's seed, is the
 * first nx vectors of each block of Sa.
 */
static result sens_loop(const variant *v, const sizes *sz, workspace *ws, double *xa, exo_rows *exo, const double *p,
                        double *hold, const double *cp, double *det_prev, Py_ssize_t n_steps, double h,
                        Py_ssize_t step0, const checks *ck, const sampling *sm, tangent_fn step_tangent,
                        tangent_fn control_tangent) {
    result out = {0, EV_NONE};
    const Py_ssize_t nxa = sz->nxa, nb = sz->nb, nhold = sz->nhold, np = sz->np, ncontrol = sz->ncontrol;
    const lanes zero = {0};
    lanes *Sa = ws->Sa.v, *Shold = ws->Shold.v, *Sa_next = ws->Sa_next.v, *Sy = ws->Sy.v;
    const lanes *dp = ws->dp.v;
    for (Py_ssize_t i = 0; i < n_steps; i++) {
        const double *e[3];
        exo_stage(exo, i, e);
        Py_ssize_t global = step0 + i;
        if (sm->every > 0 && global % sm->every == 0) {
            ws->arg[0] = xa; ws->arg[1] = e[0]; ws->arg[2] = p; ws->arg[3] = hold;
            ws->res[0] = ws->y; ws->res[1] = ws->partials;
            run_kernel(&v->k[K_CONTROL_NOMINAL], ws);
            for (Py_ssize_t b = 0; b < nb; b++) {
                const lanes *const seeds[3] = {Sa + b * nxa, Shold + b * nhold, dp + b * np};
                lanes *const outs[1] = {Sy + b * ncontrol};
                control_tangent(ws->partials, seeds, outs);
            }
            hold[sm->flag_index] = 1.0;
            for (Py_ssize_t b = 0; b < nb; b++) Shold[b * nhold + sm->flag_index] = zero;
            for (Py_ssize_t j = 0; j < sm->ntau; j++) {
                hold[sm->tau_start + j] = ws->y[sm->applied_start + j];
                for (Py_ssize_t b = 0; b < nb; b++)
                    Shold[b * nhold + sm->tau_start + j] = Sy[b * ncontrol + sm->applied_start + j];
            }
        }
        ws->arg[0] = xa; ws->arg[1] = e[0]; ws->arg[2] = e[1]; ws->arg[3] = e[2]; ws->arg[4] = p;
        ws->arg[5] = hold; ws->arg[6] = &h; ws->arg[7] = cp;
        ws->res[0] = ws->xa_next; ws->res[1] = ws->aux; ws->res[2] = ws->partials;
        run_kernel(&v->k[K_SENS_NOMINAL], ws);
        out.event = rejected_step(ck, ws->aux[ck->det_index], det_prev, ws->xa_next, nxa);
        if (out.event != EV_NONE) return out;
        for (Py_ssize_t b = 0; b < nb; b++) {
            const lanes *const seeds[3] = {Sa + b * nxa, Shold + b * nhold, dp + b * np};
            lanes *const outs[1] = {Sa_next + b * nxa};
            step_tangent(ws->partials, seeds, outs);
        }
        memcpy(xa, ws->xa_next, sizeof(double) * (size_t)nxa);
        memcpy(Sa, Sa_next, sizeof(lanes) * (size_t)(nxa * nb));
        out.steps_done = i + 1;
        if (theta_limit_reached(ck, xa)) {
            out.event = EV_THETA;
            return out;
        }
    }
    return out;
}

/* The kept steps of a chunk: traj (n x nxa), held and prior (n x nhold), C-contiguous float64. */
static int get_kept(PyObject *otraj, PyObject *oheld, PyObject *oprior, const sizes *sz, Py_ssize_t n_steps,
                    int writable, Py_buffer b[3]) {
    if (!get_doubles(otraj, &b[0], writable, n_steps * sz->nxa, "traj")) return 0;
    if (!get_doubles(oheld, &b[1], writable, n_steps * sz->nhold, "held")) {
        PyBuffer_Release(&b[0]);
        return 0;
    }
    if (!get_doubles(oprior, &b[2], writable, n_steps * sz->nhold, "prior")) {
        PyBuffer_Release(&b[1]);
        PyBuffer_Release(&b[0]);
        return 0;
    }
    return 1;
}

/* The buffers of one call of a loop: up to 8 vectors, the chunk's exogenous rows and, for the
 * adjoint's passes, the kept steps. */
typedef struct {
    Py_buffer b[8], kept[3];
    exo_rows ex;
    int got, have_exo, have_kept;
} call_buffers;

/* Open n vectors, the exogenous rows and (otraj not NULL) the kept steps; on failure the caller
 * still calls call_buffers_close. */
static int call_buffers_open(call_buffers *cb, int n, PyObject *const objs[], const int writable[],
                             const Py_ssize_t need[], const char *const what[], PyObject *oexo, const sizes *sz,
                             Py_ssize_t n_steps, PyObject *otraj, PyObject *oheld, PyObject *oprior,
                             int kept_writable) {
    memset(cb, 0, sizeof(*cb));
    for (; cb->got < n; cb->got++)
        if (!get_doubles(objs[cb->got], &cb->b[cb->got], writable[cb->got], need[cb->got], what[cb->got])) return 0;
    if (!exo_open(oexo, n_steps, sz->nexo, &cb->ex)) return 0;
    cb->have_exo = 1;
    if (otraj) {
        if (!get_kept(otraj, oheld, oprior, sz, n_steps, kept_writable, cb->kept)) return 0;
        cb->have_kept = 1;
    }
    return 1;
}

static void call_buffers_close(call_buffers *cb) {
    if (cb->have_kept)
        for (int i = 0; i < 3; i++) PyBuffer_Release(&cb->kept[i]);
    if (cb->have_exo) exo_close(&cb->ex);
    for (int i = 0; i < cb->got; i++) PyBuffer_Release(&cb->b[i]);
}

static int check_settings(const sizes *sz, Py_ssize_t n_steps, Py_ssize_t step0, const checks *ck,
                          const sampling *sm) {
    if (n_steps < 0 || sm->every < 0 || step0 < 0) {
        PyErr_SetString(PyExc_ValueError, "n_steps, step0 and hold_every must be >= 0");
        return 0;
    }
    if ((ck && (ck->theta_index < 0 || ck->theta_index >= sz->nx || ck->det_index < 0 || ck->det_index >= sz->naux)) ||
        sm->flag_index < 0 || sm->flag_index >= sz->nhold || sm->ntau < 0 || sm->tau_start < 0 ||
        sm->tau_start + sm->ntau > sz->nhold || sm->applied_start < 0 || sm->applied_start + sm->ntau > sz->ncontrol) {
        PyErr_SetString(PyExc_IndexError, "a position in checks or sampling is outside its vector");
        return 0;
    }
    return 1;
}

PyDoc_STRVAR(sens_rollout_doc,
"sens_rollout(variant, directions, xa, Sa, exo, p, hold, Shold, dp, cp, det_prev, n_steps, h, step0, checks,\n"
"             sampling)\n"
"--\n\n"
"Advance up to n_steps RK4 steps of the augmented state and its sensitivities, GIL released.\n\n"
"xa (nxa,), Sa (nxa*D, column-major, D = directions), hold (nhold,), Shold (nhold*D) and\n"
"det_prev (1,) are updated in place; dp (np*D) holds the parameter seeds, cp the cost parameters;\n"
"exo holds 2*n_steps+1 rows of the exogenous signal on the half-step grid. checks and sampling\n"
"are auvsim.core._core.rollout's tuples (auvsim.core.backend.loop_settings). Returns (steps_done, event_code).");

static PyObject *py_sens_rollout(PyObject *self, PyObject *args) {
    int vi;
    PyObject *oxa, *oSa, *oexo, *op, *ohold, *oShold, *odp, *ocp, *odet;
    Py_ssize_t nd, n_steps, step0;
    double h;
    checks ck;
    sampling sm;
    if (!PyArg_ParseTuple(args, "inOOOOOOOOOndn(nddndp)(nnnnn)", &vi, &nd, &oxa, &oSa, &oexo, &op, &ohold, &oShold,
                          &odp, &ocp, &odet, &n_steps, &h, &step0, &ck.theta_index, &ck.theta_limit,
                          &ck.theta_domain, &ck.det_index, &ck.det_threshold, &ck.det_sign_change, &sm.every,
                          &sm.flag_index, &sm.tau_start, &sm.applied_start, &sm.ntau))
        return NULL;
    const variant *v = get_variant(vi);
    if (!v) return NULL;
    if (nd < 1) {
        PyErr_SetString(PyExc_ValueError, "directions must be >= 1");
        return NULL;
    }
    sizes sz = variant_sizes(v);
    sz.nd = nd;
    sz.nb = (nd + LANES - 1) / LANES;
    if (!check_settings(&sz, n_steps, step0, &ck, &sm)) return NULL;
    PyObject *const objs[8] = {oxa, oSa, op, ohold, oShold, odp, ocp, odet};
    const int writable[8] = {1, 1, 0, 1, 1, 0, 0, 1};
    const Py_ssize_t need[8] = {sz.nxa, sz.nxa * nd, sz.np, sz.nhold, sz.nhold * nd, sz.np * nd, sz.ncp, 1};
    const char *const what[8] = {"xa", "Sa", "p", "hold", "Shold", "dp", "cp", "det_prev"};
    call_buffers cb;
    PyObject *ret = NULL;
    if (!call_buffers_open(&cb, 8, objs, writable, need, what, oexo, &sz, n_steps, NULL, NULL, NULL, 0)) goto done;
    {
        Py_buffer *b = cb.b;
        workspace ws;
        if (!workspace_alloc(v, &ws, sz.nb)) {
            PyErr_NoMemory();
            goto done;
        }
        to_lanes(ws.Sa.v, b[1].buf, sz.nxa, nd, sz.nb);
        to_lanes(ws.Shold.v, b[4].buf, sz.nhold, nd, sz.nb);
        to_lanes(ws.dp.v, b[5].buf, sz.np, nd, sz.nb);
        result res;
        /* the small buffers the loop writes at every step: xa, hold, det_prev */
        private_copy pc[3];
        double *const callers[3] = {b[0].buf, b[3].buf, b[7].buf};
        const Py_ssize_t lengths[3] = {need[0], need[3], need[7]};
        if (!private_open(pc, 3, callers, lengths)) {
            workspace_free(&ws);
            goto done;
        }
        const tangent_fn step_tangent = tangent_build(&v->t[T_SENS]);
        const tangent_fn control_tangent = tangent_build(&v->t[T_CONTROL]);
        Py_BEGIN_ALLOW_THREADS
        res = sens_loop(v, &sz, &ws, pc[0].local, &cb.ex, b[2].buf, pc[1].local, b[6].buf, pc[2].local, n_steps, h,
                        step0, &ck, &sm, step_tangent, control_tangent);
        private_close(pc, 3);
        from_lanes(b[1].buf, ws.Sa.v, sz.nxa, nd);
        from_lanes(b[4].buf, ws.Shold.v, sz.nhold, nd);
        Py_END_ALLOW_THREADS
        workspace_free(&ws);
        ret = Py_BuildValue("ni", res.steps_done, res.event);
    }
done:
    call_buffers_close(&cb);
    return ret;
}

/*
 * The adjoint (reverse-mode) gradient of a function of the running costs (docs/tuning.md §8), in two
 * passes over the same chunks of steps:
 *
 * aug_loop: the forward pass, the augmented state alone (no sensitivities), with the hold and the
 * events of sens_loop; it keeps, for every step i, the state xa_i it starts from (traj row i), the
 * hold it uses (held row i) and the hold before the sampling at its start (prior row i).
 *
 * adj_loop: the backward pass over the kept steps, last to first.  lam_xa enters as dJ/d xa_{n}
 * (of the chunk's last state) and leaves as dJ/d xa_0; lam_hold is dJ/d(hold after the chunk);
 * grad_p accumulates dJ/dp.  Step i:  lam_xa, lam_hold += (d xa_{i+1}/d(xa_i, hold_i))^T lam_xa,
 * grad_p += (d xa_{i+1}/dp)^T lam_xa; then, at a sampling instant, the held entries (flag and
 * command) were set from the control: their adjoint moves through it to (x_i, the prior hold, p)
 * and they are zeroed (they do not depend on the prior hold otherwise).
 */
static result aug_loop(const variant *v, const sizes *sz, workspace *ws, double *xa, exo_rows *exo, const double *p,
                       double *hold, const double *cp, double *det_prev, Py_ssize_t n_steps, double h,
                       Py_ssize_t step0, const checks *ck, const sampling *sm, double *traj, double *held,
                       double *prior) {
    result out = {0, EV_NONE};
    const Py_ssize_t nxa = sz->nxa, nhold = sz->nhold;
    for (Py_ssize_t i = 0; i < n_steps; i++) {
        const double *e[3];
        exo_stage(exo, i, e);
        Py_ssize_t global = step0 + i;
        memcpy(prior + (size_t)i * (size_t)nhold, hold, sizeof(double) * (size_t)nhold);
        if (sm->every > 0 && global % sm->every == 0) {
            ws->arg[0] = xa; ws->arg[1] = e[0]; ws->arg[2] = p; ws->arg[3] = hold; ws->arg[4] = ws->mu;
            memset(ws->mu, 0, sizeof(double) * (size_t)sz->ncontrol);
            ws->res[0] = ws->y; ws->res[1] = NULL; ws->res[2] = NULL; ws->res[3] = NULL;
            run_kernel(&v->k[K_ADJ_CONTROL], ws);
            hold[sm->flag_index] = 1.0;
            for (Py_ssize_t j = 0; j < sm->ntau; j++) hold[sm->tau_start + j] = ws->y[sm->applied_start + j];
        }
        memcpy(traj + (size_t)i * (size_t)nxa, xa, sizeof(double) * (size_t)nxa);
        memcpy(held + (size_t)i * (size_t)nhold, hold, sizeof(double) * (size_t)nhold);
        ws->arg[0] = xa; ws->arg[1] = e[0]; ws->arg[2] = e[1]; ws->arg[3] = e[2]; ws->arg[4] = p;
        ws->arg[5] = hold; ws->arg[6] = &h; ws->arg[7] = cp;
        ws->res[0] = ws->xa_next; ws->res[1] = ws->aux;
        run_kernel(&v->k[K_AUG_STEP], ws);
        out.event = rejected_step(ck, ws->aux[ck->det_index], det_prev, ws->xa_next, nxa);
        if (out.event != EV_NONE) return out;
        memcpy(xa, ws->xa_next, sizeof(double) * (size_t)nxa);
        out.steps_done = i + 1;
        if (theta_limit_reached(ck, xa)) {
            out.event = EV_THETA;
            return out;
        }
    }
    return out;
}

static void adj_loop(const variant *v, const sizes *sz, workspace *ws, double *lam_xa, double *lam_hold,
                     double *grad_p, exo_rows *exo, const double *p, const double *cp, Py_ssize_t n_steps, double h,
                     Py_ssize_t step0, const sampling *sm, const double *traj, const double *held,
                     const double *prior) {
    const Py_ssize_t nxa = sz->nxa, nx = sz->nx, nhold = sz->nhold, np = sz->np;
    for (Py_ssize_t i = n_steps - 1; i >= 0; i--) {
        const double *e[3];
        exo_stage(exo, i, e);
        const double *xa = traj + (size_t)i * (size_t)nxa;
        ws->arg[0] = xa; ws->arg[1] = e[0]; ws->arg[2] = e[1]; ws->arg[3] = e[2]; ws->arg[4] = p;
        ws->arg[5] = held + (size_t)i * (size_t)nhold; ws->arg[6] = &h; ws->arg[7] = cp; ws->arg[8] = lam_xa;
        ws->res[0] = ws->lam_xa; ws->res[1] = ws->lam_hold; ws->res[2] = ws->lam_p;
        run_kernel(&v->k[K_ADJ_STEP], ws);
        memcpy(lam_xa, ws->lam_xa, sizeof(double) * (size_t)nxa);
        for (Py_ssize_t j = 0; j < nhold; j++) lam_hold[j] += ws->lam_hold[j];
        for (Py_ssize_t j = 0; j < np; j++) grad_p[j] += ws->lam_p[j];
        if (sm->every > 0 && (step0 + i) % sm->every == 0) {
            memset(ws->mu, 0, sizeof(double) * (size_t)sz->ncontrol);
            for (Py_ssize_t j = 0; j < sm->ntau; j++) {
                ws->mu[sm->applied_start + j] = lam_hold[sm->tau_start + j];
                lam_hold[sm->tau_start + j] = 0.0;
            }
            lam_hold[sm->flag_index] = 0.0;
            ws->arg[0] = xa; ws->arg[1] = e[0]; ws->arg[2] = p; ws->arg[3] = prior + (size_t)i * (size_t)nhold;
            ws->arg[4] = ws->mu;
            ws->res[0] = NULL; ws->res[1] = ws->lam_x; ws->res[2] = ws->lam_hold; ws->res[3] = ws->lam_p;
            run_kernel(&v->k[K_ADJ_CONTROL], ws);
            for (Py_ssize_t j = 0; j < nx; j++) lam_xa[j] += ws->lam_x[j];
            for (Py_ssize_t j = 0; j < nhold; j++) lam_hold[j] += ws->lam_hold[j];
            for (Py_ssize_t j = 0; j < np; j++) grad_p[j] += ws->lam_p[j];
        }
    }
}


PyDoc_STRVAR(aug_rollout_doc,
"aug_rollout(variant, xa, exo, p, hold, cp, det_prev, n_steps, h, step0, checks, sampling, traj, held, prior)\n"
"--\n\n"
"The adjoint's forward pass: advance the augmented state xa (no sensitivities) up to n_steps\n"
"steps, GIL released, keeping for each step i the state it starts from (traj[i], nxa), the hold\n"
"it uses (held[i]) and the hold before its sampling (prior[i]). xa, hold, det_prev are updated\n"
"in place; exo as for sens_rollout. Returns (steps_done, event_code).");

static PyObject *py_aug_rollout(PyObject *self, PyObject *args) {
    int vi;
    PyObject *oxa, *oexo, *op, *ohold, *ocp, *odet, *otraj, *oheld, *oprior;
    Py_ssize_t n_steps, step0;
    double h;
    checks ck;
    sampling sm;
    if (!PyArg_ParseTuple(args, "iOOOOOOndn(nddndp)(nnnnn)OOO", &vi, &oxa, &oexo, &op, &ohold, &ocp, &odet, &n_steps,
                          &h, &step0, &ck.theta_index, &ck.theta_limit, &ck.theta_domain, &ck.det_index,
                          &ck.det_threshold, &ck.det_sign_change, &sm.every, &sm.flag_index, &sm.tau_start,
                          &sm.applied_start, &sm.ntau, &otraj, &oheld, &oprior))
        return NULL;
    const variant *v = get_variant(vi);
    if (!v) return NULL;
    sizes sz = variant_sizes(v);
    if (!check_settings(&sz, n_steps, step0, &ck, &sm)) return NULL;
    PyObject *const objs[5] = {oxa, op, ohold, ocp, odet};
    const int writable[5] = {1, 0, 1, 0, 1};
    const Py_ssize_t need[5] = {sz.nxa, sz.np, sz.nhold, sz.ncp, 1};
    const char *const what[5] = {"xa", "p", "hold", "cp", "det_prev"};
    call_buffers cb;
    PyObject *ret = NULL;
    if (!call_buffers_open(&cb, 5, objs, writable, need, what, oexo, &sz, n_steps, otraj, oheld, oprior, 1))
        goto done;
    {
        Py_buffer *b = cb.b, *kept = cb.kept;
        workspace ws;
        if (!workspace_alloc(v, &ws, 0)) {
            PyErr_NoMemory();
            goto done;
        }
        result res;
        Py_BEGIN_ALLOW_THREADS
        res = aug_loop(v, &sz, &ws, b[0].buf, &cb.ex, b[1].buf, b[2].buf, b[3].buf, b[4].buf, n_steps, h, step0, &ck,
                       &sm,
                       kept[0].buf, kept[1].buf, kept[2].buf);
        Py_END_ALLOW_THREADS
        workspace_free(&ws);
        ret = Py_BuildValue("ni", res.steps_done, res.event);
    }
done:
    call_buffers_close(&cb);
    return ret;
}

PyDoc_STRVAR(adj_sweep_doc,
"adj_sweep(variant, lam_xa, lam_hold, grad_p, exo, p, cp, n_steps, h, step0, sampling, traj, held, prior)\n"
"--\n\n"
"The adjoint's backward pass over n_steps kept steps (aug_rollout's traj, held, prior), last to\n"
"first, GIL released. lam_xa (nxa) enters as dJ/dxa after the last step and leaves as dJ/dxa\n"
"before the first; lam_hold (nhold) likewise for the hold; grad_p (np) accumulates dJ/dp.");

static PyObject *py_adj_sweep(PyObject *self, PyObject *args) {
    int vi;
    PyObject *olam, *olamh, *ograd, *oexo, *op, *ocp, *otraj, *oheld, *oprior;
    Py_ssize_t n_steps, step0;
    double h;
    sampling sm;
    if (!PyArg_ParseTuple(args, "iOOOOOOndn(nnnnn)OOO", &vi, &olam, &olamh, &ograd, &oexo, &op, &ocp, &n_steps, &h,
                          &step0, &sm.every, &sm.flag_index, &sm.tau_start, &sm.applied_start, &sm.ntau, &otraj,
                          &oheld, &oprior))
        return NULL;
    const variant *v = get_variant(vi);
    if (!v) return NULL;
    sizes sz = variant_sizes(v);
    if (!check_settings(&sz, n_steps, step0, NULL, &sm)) return NULL;
    PyObject *const objs[5] = {olam, olamh, ograd, op, ocp};
    const int writable[5] = {1, 1, 1, 0, 0};
    const Py_ssize_t need[5] = {sz.nxa, sz.nhold, sz.np, sz.np, sz.ncp};
    const char *const what[5] = {"lam_xa", "lam_hold", "grad_p", "p", "cp"};
    call_buffers cb;
    PyObject *ret = NULL;
    if (!call_buffers_open(&cb, 5, objs, writable, need, what, oexo, &sz, n_steps, otraj, oheld, oprior, 0))
        goto done;
    {
        Py_buffer *b = cb.b, *kept = cb.kept;
        workspace ws;
        if (!workspace_alloc(v, &ws, 0)) {
            PyErr_NoMemory();
            goto done;
        }
        Py_BEGIN_ALLOW_THREADS
        adj_loop(v, &sz, &ws, b[0].buf, b[1].buf, b[2].buf, &cb.ex, b[3].buf, b[4].buf, n_steps, h, step0, &sm,
                 kept[0].buf, kept[1].buf, kept[2].buf);
        Py_END_ALLOW_THREADS
        workspace_free(&ws);
        Py_INCREF(Py_None);
        ret = Py_None;
    }
done:
    call_buffers_close(&cb);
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
    if (!fn || (fn == t->avx2 && !avx2_available())) {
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

static PyObject *py_tangent_build(PyObject *self, PyObject *args) {
    const char *build = NULL;
    if (!PyArg_ParseTuple(args, "|z", &build)) return NULL;
    PyObject *previous = PyUnicode_FromString(use_avx2 ? "avx2" : "generic");
    if (!previous || !build) return previous;
    if (strcmp(build, "generic") == 0) use_avx2 = 0;
    else if (strcmp(build, "avx2") == 0 && avx2_available()) use_avx2 = 1;
    else {
        Py_DECREF(previous);
        PyErr_Format(PyExc_ValueError, "tangent build %s is not available here (generic%s)", build,
                     avx2_available() ? ", avx2" : "");
        return NULL;
    }
    return previous;
}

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
    {"sens_rollout", py_sens_rollout, METH_VARARGS, sens_rollout_doc},
    {"aug_rollout", py_aug_rollout, METH_VARARGS, aug_rollout_doc},
    {"adj_sweep", py_adj_sweep, METH_VARARGS, adj_sweep_doc},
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
    use_avx2 = avx2_available();
    return PyModule_Create(&module);
}

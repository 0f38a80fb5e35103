/*
 * The three loops of auvsim/tune/_sensitivity.c over the generated sensitivity kernels, and their work
 * memory: sens_loop (forward mode: the nominal step, then the tangents of LANES directions per call),
 * aug_loop and adj_loop (the adjoint's forward pass and backward sweep).  Included once, by
 * _sensitivity.c, after the variant table's types (variant, sizes, lanes, tangent_fn, the kinds).
 */
#ifndef AUVSIM_SENSITIVITY_LOOPS_H
#define AUVSIM_SENSITIVITY_LOOPS_H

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
static result sens_loop(const variant *v, const sizes *sz, workspace *ws, const loop_settings *ls, double *xa,
                        exo_rows *exo, const double *p, double *hold, const double *cp, double *det_prev,
                        Py_ssize_t n_steps, Py_ssize_t step0, tangent_fn step_tangent, tangent_fn control_tangent) {
    result out = {0, EV_NONE};
    const checks *ck = &ls->ck;
    const sampling *sm = &ls->sm;
    double h = ls->h;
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
static result aug_loop(const variant *v, const sizes *sz, workspace *ws, const loop_settings *ls, double *xa,
                       exo_rows *exo, const double *p, double *hold, const double *cp, double *det_prev,
                       Py_ssize_t n_steps, Py_ssize_t step0, double *traj, double *held, double *prior) {
    result out = {0, EV_NONE};
    const checks *ck = &ls->ck;
    const sampling *sm = &ls->sm;
    double h = ls->h;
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

static void adj_loop(const variant *v, const sizes *sz, workspace *ws, const loop_settings *ls, double *lam_xa,
                     double *lam_hold, double *grad_p, exo_rows *exo, const double *p, const double *cp,
                     Py_ssize_t n_steps, Py_ssize_t step0, const double *traj, const double *held,
                     const double *prior) {
    const sampling *sm = &ls->sm;
    double h = ls->h;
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

#endif

"""The contenders and the pieces of auvsim.simulate, timed by the suites.

Every function returns ``(seconds, final state[, extra])`` (the costs of a piece alone return
the seconds). The workload is the exact law's closed loop (see common.py), classical RK4:

  1  auvsim's compiled rollout (auvsim.core._core.rollout, which runs the fused step_record kernel on
     recorded steps), called as auvsim.simulate calls it (np.empty recorder, chunks, reference
     rows from the exo rows), and auvsim.simulate itself
  2  the same CasADi "step" Function, evaluated in-process once per step from Python
  3  the whole horizon as one step.mapaccum(N), evaluated in-process
  4  a NumPy right-hand side (numpy_closed_loop.py) with scipy.integrate.solve_ivp (RK45) at
     matched final-state accuracy
  5  casadi.external on generated/auvsim_generated.c compiled here, once per step
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import time

import casadi as ca
import numpy as np
import numpy_closed_loop
import settings
from scipy.integrate import solve_ivp

import auvsim
from auvsim import manifest
from auvsim.core import _core, exogenous, results
from auvsim.core.monitor import Monitor
from derivation.closed_loop import build_functions
from derivation.controller import LawOptions

perf = time.perf_counter
NX, NY, NHOLD, NEXO = len(manifest.STATE), len(manifest.OUTPUT), len(manifest.HOLD), len(manifest.EXO)
STEP_AUX = manifest.layout("step_aux")
#: aux[DET] of the step: det(I - G) at the step's start (NaN when the law is not defined there).
DET = STEP_AUX.index("decoupling_det")
#: The columns of an exo row that hold p_d, as auvsim.simulate records them (x_d, y_d, z_d).
REFERENCE_COLUMNS = manifest.EXO.indices(manifest.JET.group_names("p_d0"))
JET_COLUMNS = manifest.EXO.slice("jet")
DISTURBANCE_COLUMNS = manifest.EXO.slice("disturbance")


class Context:
    """One scenario's inputs and functions, built once, shared by the contenders."""

    def __init__(self, sc):
        self.sc = sc
        self.vi = manifest.variant_index(sc.variant)
        self.h = sc.integrator.h
        self.n_full = int(round((sc.integrator.t_final - sc.integrator.t_start) / self.h))
        self.x0 = sc.initial_state()
        self.p = sc.param_vector()
        self.theta_limit = math.radians(sc.events.theta_limit_deg)
        self.det_threshold = sc.events.det_threshold
        self.det_sign_change = bool(sc.events.det_sign_change)
        self.settings = sc.run_inputs.settings
        self.exo_full = sc.exo(np.arange(2 * self.n_full + 1) * (self.h / 2))
        options = manifest.load()["variants"][sc.variant]["options"]
        self.options = LawOptions(**options)
        self.funcs = build_functions(sc.variant, self.options)
        # the same law with the smooth virtual-velocity limit compiled in: the structure of every
        # variant before commit 8ee1a7d (identity at virtual_velocity_max = inf, as here)
        self.previous_options = dataclasses.replace(self.options, virtual_velocity_limit="smooth")
        self.previous_name = f"{sc.variant}_vlimit"
        self.step = self.funcs["step"]
        self.mapaccum = {}
        self.mapaccum_build_s = {}
        self.external = None
        self.numpy_tol = None
        self.kernel_ops = None

    def rollout(self, x, exo, n, step0, k, rec_x, rec_y, hold, det_prev, monitor=None, settings=None, p=None):
        """One call of the C loop; ``exo``: whole rows, or a chunk's keyword arguments (ExoChunk.arguments)."""
        rows = exo if isinstance(exo, dict) else {"rows": exo}
        return _core.rollout(variant=self.vi, settings=self.settings if settings is None else settings,
                             p=self.p if p is None else p, x=x,
                             hold=hold, det_prev=det_prev, n_steps=n, step0=step0, record_every=k, rec_x=rec_x,
                             rec_y=rec_y, **rows, **(monitor or {}))


# --------------------------------------------------------------------------------------
# contender 1 and the pieces of simulate
# --------------------------------------------------------------------------------------
def c1_rollout(ctx, n, k=1, chunk=settings.CHUNK_STEPS):
    """Contender 1: _core.rollout driven exactly as auvsim.simulate drives it, minus the dataset:
    the uninitialised recorder (np.empty, as simulate's Recorder), the exogenous chunks of
    ``auvsim.core.exogenous.ExoRows`` (the cached jet read in place, chunks ending where the shaped start
    ends), one _core.rollout call per chunk (which runs the fused step_record kernel on recorded
    steps), the recorded indices and the reference positions taken from the chunk's jet."""
    sc = ctx.sc
    t0 = perf()
    x = ctx.x0.copy()
    hold = np.zeros(NHOLD)
    det_prev = np.zeros(1)
    monitor = Monitor(sc)
    rows = n // k + 2
    rec_x = np.empty((rows, NX))
    rec_y = np.empty((rows, NY))
    index = np.empty(rows, dtype=np.int64)
    reference = np.empty((rows, 3))
    n_rec, step = 0, 0
    exo_rows = exogenous.ExoRows(sc, n)
    while step < n:
        m = exo_rows.chunk_length(step, min(chunk, n - step))
        exo = exo_rows.chunk(step, m)
        buffers = monitor.buffers()
        done, code, got = ctx.rollout(x, exo.arguments, m, step, k, rec_x[n_rec:], rec_y[n_rec:], hold, det_prev,
                                      buffers)
        monitor.commit(buffers)
        recorded = (step + k - 1) // k * k + k * np.arange(got)
        index[n_rec:n_rec + got] = recorded
        reference[n_rec:n_rec + got] = exo.jet_columns(2 * (recorded - step), REFERENCE_COLUMNS)
        n_rec += got
        step += done
        if code:
            raise RuntimeError(f"event {code} at step {step}")
    dt = perf() - t0
    return dt, x, rec_x[:n_rec]


def dataset_cost(ctx, n):
    """auvsim.core.results.make_dataset alone on a record of n + 1 rows (as simulate calls it: views)."""
    rows = n + 1
    rec_x, rec_y = np.random.default_rng(0).normal(size=(rows + 1, NX)), np.ones((rows + 1, NY))
    ref = np.zeros((rows + 1, 3))
    t = ctx.sc.integrator.t_start + np.arange(rows) * ctx.h
    t0 = perf()
    results.make_dataset(t, rec_x[:rows], rec_y[:rows], manifest.STATE_NAMES, manifest.OUTPUT_NAMES, ref[:rows], {})
    return perf() - t0


def exo_cost(ctx, n, chunk=settings.CHUNK_STEPS):
    """Time of the exogenous chunks alone, as simulate prepares them (``ExoRows``: the jet from the
    process-wide cache, which an earlier run of the same reference has filled)."""
    sc = ctx.sc
    t0 = perf()
    rows = exogenous.ExoRows(sc, n)
    step = 0
    while step < n:
        m = rows.chunk_length(step, min(chunk, n - step))
        rows.chunk(step, m)
        step += m
    return perf() - t0


def bare_rollout(ctx, n, k=1, touched=True):
    """The bare C rollout: one call over all n steps, inputs and record arrays prepared beforehand.
    touched=True: the record arrays are filled (np.full) before the clock starts, so the C loop
    pays no first-touch page faults (the strict reference of the overhead target); False: fresh
    np.empty arrays, whose pages are first touched inside the timed call, as in simulate."""
    x = ctx.x0.copy()
    hold = np.zeros(NHOLD)
    det_prev = np.zeros(1)
    rows = n // k + 2
    alloc = (lambda shape: np.full(shape, np.nan)) if touched else np.empty
    rec_x = alloc((rows, NX))
    rec_y = alloc((rows, NY))
    exo = ctx.exo_full[:2 * n + 1]
    t0 = perf()
    done, code, _ = ctx.rollout(x, exo, n, 0, k, rec_x, rec_y, hold, det_prev)
    dt = perf() - t0
    assert done == n and code == 0
    return dt, x


def sim(ctx, n, k=1, progress=False):
    """auvsim.simulate end to end."""
    with open(os.devnull, "w") as null, contextlib.redirect_stderr(null):
        t0 = perf()
        ds = auvsim.simulate(ctx.sc, t_final=n * ctx.h, record_every=k, progress=progress)
        dt = perf() - t0
    assert ds.attrs["completed"] == 1 and ds.attrs["steps_done"] == n
    x = np.array([ds[name].values[-1] for name in manifest.STATE_NAMES])
    return dt, x


# --------------------------------------------------------------------------------------
# contenders 2, 3, 5: the CasADi step Function
# --------------------------------------------------------------------------------------
def c2_tuned(ctx, n, fn=None):
    """Contender 2 (and 5 with fn=external): one Function call per step, state kept as a DM,
    constant inputs converted once, exo rows passed as NumPy rows."""
    fn = fn or ctx.step
    exo = ctx.exo_full
    p, hold, h = ca.DM(ctx.p), ca.DM.zeros(NHOLD), ca.DM(ctx.h)
    t0 = perf()
    x = ca.DM(ctx.x0)
    states = [x]
    for i in range(n):
        x, aux = fn(x, exo[2 * i], exo[2 * i + 1], exo[2 * i + 2], p, hold, h)
        states.append(x)
    dt = perf() - t0
    return dt, np.asarray(x, dtype=float).ravel()


def buffer_loop(ctx, n, fn=None):
    """Contender 2 (or 5 with fn=external) through CasADi's low-overhead FunctionBuffer API:
    NumPy arrays bound once as argument/result memory, one eval() call per step."""
    fn = fn or ctx.step
    buf, evaluate = fn.buffer()
    exo = ctx.exo_full
    x, x_next, aux = ctx.x0.copy(), np.zeros(NX), np.zeros(len(STEP_AUX))
    e0, e1, e2 = (np.zeros(NEXO) for _ in range(3))
    p, hold, h = ctx.p.copy(), np.zeros(NHOLD), np.array([ctx.h])
    for i, a in enumerate((x, e0, e1, e2, p, hold, h)):
        buf.set_arg(i, memoryview(a))
    buf.set_res(0, memoryview(x_next))
    buf.set_res(1, memoryview(aux))
    t0 = perf()
    X = np.empty((n + 1, NX))
    X[0] = x
    for i in range(n):
        e0[:] = exo[2 * i]
        e1[:] = exo[2 * i + 1]
        e2[:] = exo[2 * i + 2]
        evaluate()
        x[:] = x_next
        X[i + 1] = x
    dt = perf() - t0
    return dt, x.copy()


def c2_naive(ctx, n):
    """Contender 2 called as auvsim.core.backend.CasadiBackend does: NumPy in, NumPy out, checks."""
    step, exo = ctx.step, ctx.exo_full
    p, hold, h = ctx.p, np.zeros(NHOLD), ctx.h
    t0 = perf()
    x = ctx.x0.copy()
    X = np.empty((n + 1, NX))
    X[0] = x
    for i in range(n):
        x_next, aux = step(x, exo[2 * i], exo[2 * i + 1], exo[2 * i + 2], p, hold, h)
        x_next = np.asarray(x_next).ravel()
        if math.isnan(float(aux[DET])) or not np.all(np.isfinite(x_next)):
            raise RuntimeError("non-finite")
        x = x_next
        X[i + 1] = x
    dt = perf() - t0
    return dt, x


def build_mapaccum(ctx, n):
    if n not in ctx.mapaccum:
        t0 = perf()
        ctx.mapaccum[n] = ctx.step.mapaccum("rollout", n)  # MX Function of n calls of the SX step
        ctx.mapaccum_build_s[n] = perf() - t0
    return ctx.mapaccum[n]


def c3_mapaccum(ctx, n):
    """Contender 3: the whole horizon as one mapaccum call (exo rows as NEXO x n matrices)."""
    F = build_mapaccum(ctx, n)
    exo = ctx.exo_full
    t0 = perf()
    e0 = np.ascontiguousarray(exo[0:2 * n:2].T)
    e1 = np.ascontiguousarray(exo[1:2 * n:2].T)
    e2 = np.ascontiguousarray(exo[2:2 * n + 1:2].T)
    x_all, aux = F(ctx.x0, e0, e1, e2, ctx.p, np.zeros(NHOLD), ctx.h)
    X = np.asarray(x_all)
    dt = perf() - t0
    return dt, X[:, -1].copy()


def c5_external(ctx, n):
    return c2_tuned(ctx, n, fn=ctx.external)


def c5_buffer(ctx, n):
    return buffer_loop(ctx, n, ctx.external)


# --------------------------------------------------------------------------------------
# contender 4: NumPy right-hand side, SciPy RK45
# --------------------------------------------------------------------------------------
def c4_numpy(ctx, T, tol=None, t_eval=None):
    """Contender 4: hand-written NumPy right-hand side, solve_ivp RK45."""
    f = numpy_closed_loop.from_scenario(ctx.sc, manifest.STATE_NAMES)
    tol = tol or ctx.numpy_tol
    t0 = perf()
    sol = solve_ivp(f, (0.0, T), ctx.x0, method="RK45", rtol=tol, atol=tol, t_eval=t_eval)
    dt = perf() - t0
    assert sol.success
    return dt, sol.y[:, -1].copy(), {"nfev": int(sol.nfev), "steps": int(sol.t.size - 1), "sol": sol}


def c4_task(ctx, T):
    dt, x, info = c4_numpy(ctx, T)
    return dt, x, {"nfev": info["nfev"], "steps": info["steps"]}


def c4_compiled_rhs(ctx, T):
    """SciPy RK45 at the same tolerance with auvsim's compiled rhs as the callback (SciPy's own cost)."""
    rhs = compiled_rhs_callback(ctx)
    t0 = perf()
    sol = solve_ivp(rhs, (0.0, T), ctx.x0, method="RK45", rtol=ctx.numpy_tol, atol=ctx.numpy_tol)
    dt = perf() - t0
    return dt, sol.y[:, -1].copy(), {"nfev": int(sol.nfev), "steps": int(sol.t.size - 1)}


def compiled_rhs_callback(ctx):
    """solve_ivp right-hand side calling auvsim's compiled rhs (for calibrating the tolerance); the
    jet is the NumPy contender's own (the same helix), the disturbance the scenario's."""
    f = numpy_closed_loop.from_scenario(ctx.sc, manifest.STATE_NAMES)
    p, hold, vi, kind = ctx.p, np.zeros(NHOLD), ctx.vi, manifest.KIND_INDEX["rhs"]
    exo = np.empty(NEXO)
    exo[DISTURBANCE_COLUMNS] = ctx.sc.exo([ctx.sc.integrator.t_start])[0, DISTURBANCE_COLUMNS]

    def rhs(t, x):
        exo[JET_COLUMNS] = np.ravel(f.jet(t))
        out = np.empty(NX)
        _core.evaluate(vi, kind, [np.ascontiguousarray(x, dtype=float), exo, p, hold], [out])
        return out

    return rhs

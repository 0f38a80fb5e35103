"""Forward sensitivities of a whole run: d(running costs)/d(parameters) through every RK4 step.

The generated kernels (``derivation/sensitivity.py``, compiled into
``auvsim.tune._sensitivity``) advance the augmented state xa = (x, running costs)
and Sa = d xa / d theta through one RK4 step exactly: the derivative of the
discrete step by CasADi's forward AD.  :func:`run` drives them over a whole
horizon in chunks, like :func:`auvsim.core.simulation.run_loop` drives the plain
rollout: the same exogenous rows (:class:`auvsim.core.exogenous.ExoRows`), the
same zero-order hold and the same events.  The tuned parameters theta are
seeds: ``dp`` (d p / d theta) has a column per parameter, so any subset of
the parameter layout (the family's, ``sc.layouts.param``) is chosen at run time.  At each step the
C loop computes the nominal step once and the tangents of ``LANES`` directions per
call of a vectorised kernel (docs/tuning.md §9).  With several threads the
parameters are split into groups of whole vectors of lanes; the groups advance
the same nominal trajectory independently, so they can run on separate threads
(the C loop releases the GIL).

The result holds the cumulative running costs and their sensitivities at the
*snapshot* steps the caller asks for (the objectives of :mod:`auvsim.tune.objectives`
are functions of those numbers).  After an event the costs stay at their
value at the last accepted state: the gradient is then that of the truncated
run with its end time held fixed (docs/tuning.md §2).
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from derivation.layout import VectorLayout

from .. import interrupts, manifest
from ..core import events, exogenous
from ..core.exogenous import ExoRows, whole_rows
from ..exceptions import ArgumentError, AuvsimError
from ..scenario import load_scenario

#: Kind index of each CasADi-generated kernel in auvsim/tune/_sensitivity.c, and of each tangent kernel.
KIND_INDEX = {"sens_nominal": 0, "control_nominal": 1, "aug_step": 2, "adj_step": 3, "adj_control": 4}
TANGENT_INDEX = {"sens_tangent": 0, "control_tangent": 1}
#: Steps per call of the C loop (a chunk ends at every snapshot too). The rows of the exogenous
#: signal are the same whatever the chunking.
DEFAULT_CHUNK_STEPS = 20000

#: Parameters that the scenario ties together: D_j = B_j (Eq. 36-38, checked by
#: ``Controller.check``).  Tuning ``B_j`` moves both; ``D_j`` is not a separate direction.
TIED = {f"B_{a}": (f"B_{a}", f"D_{a}") for a in "uqr"}
FOLLOWERS = {f"D_{a}": f"B_{a}" for a in "uqr"}


@lru_cache(maxsize=1)
def load_manifest():
    """The sensitivity manifest (written by ``derivation/sensitivity.py`` next to the generated C)."""
    return manifest.read("sensitivity_manifest.json")


def _layout(name):
    return VectorLayout.from_manifest(load_manifest()["layouts"][name])


COST = _layout("cost")
COST_PARAMS = _layout("cost_params")
#: Directions per call of a tangent kernel (derivation/tangent_c.py).
LANES = int(load_manifest()["lanes"])


def variant_names():
    """The variants with sensitivity kernels, in index order."""
    return tuple(load_manifest()["variants"])


def check_supported(sc):
    """Raise :class:`ArgumentError` unless the scenario's run can be differentiated here."""
    if sc.variant not in variant_names():
        raise ArgumentError(f"scenario {sc.name!r} runs variant {sc.variant!r}, which has no sensitivity kernels; "
                            f"generated for: {', '.join(variant_names())} (derivation/sensitivity.py)")
    if sc.sensors.enabled:
        raise ArgumentError(f"scenario {sc.name!r} has [sensors] on; sensitivities are generated for the still-water "
                            "loop only")


def seed_matrix(names, param_layout=None):
    """d p / d theta for the parameters ``names``: (len(names), len(param_layout)), one row per parameter.

    ``param_layout`` is the parameter layout of the variant's family (default: the paper's,
    ``manifest.PARAM``; a scenario's is ``sc.layouts.param``).  A tied parameter (:data:`TIED`)
    has ones at every entry it sets.
    """
    param_layout = param_layout or manifest.PARAM
    rows = np.zeros((len(names), len(param_layout)))
    for i, name in enumerate(names):
        check_parameter_name(name, param_layout)
        for entry in TIED.get(name, (name,)):
            rows[i, param_layout.index(entry)] = 1.0
    return rows


def check_parameter_name(name, param_layout=None):
    """Raise :class:`ArgumentError` unless ``name`` can be tuned in ``param_layout`` (default: the paper's)."""
    param_layout = param_layout or manifest.PARAM
    if name in FOLLOWERS:
        raise ArgumentError(f"parameter {name!r} is tied to {FOLLOWERS[name]!r} (D_j = B_j, Eq. 36-38): "
                            f"use {FOLLOWERS[name]!r}, which sets both")
    if name not in param_layout.names:
        raise ArgumentError(f"unknown parameter {name!r}; parameters: {', '.join(param_layout.names)}")


def apply_parameters(p, names, values, param_layout=None):
    """A copy of the parameter vector ``p`` (in ``param_layout``, default the paper's) with ``names`` set to
    ``values`` (tied entries too)."""
    param_layout = param_layout or manifest.PARAM
    out = np.array(p, dtype=float)
    for name, value in zip(names, values):
        check_parameter_name(name, param_layout)
        for entry in TIED.get(name, (name,)):
            out[param_layout.index(entry)] = float(value)
    return out


# --- kernels ------------------------------------------------------------------------------------
class CompiledKernels:
    """``auvsim.tune._sensitivity`` (the C loop; GIL released)."""

    name = "compiled"

    def __init__(self):
        from . import _sensitivity  # noqa: PLC0415

        if tuple(_sensitivity.variants()) != variant_names() or _sensitivity.lanes() != LANES:
            raise ImportError(f"compiled sensitivity kernels {_sensitivity.variants()} differ from the manifest's "
                              f"{variant_names()}: reinstall auvsim")
        self.sens_rollout = _sensitivity.sens_rollout
        self.aug_rollout = _sensitivity.aug_rollout
        self.adj_sweep = _sensitivity.adj_sweep
        self.evaluate = _sensitivity.evaluate
        self.evaluate_tangent = _sensitivity.evaluate_tangent
        self.tangent_build = _sensitivity.tangent_build


@lru_cache(maxsize=None)
def casadi_functions(variant, directions=1):
    """The CasADi functions the kernels of ``variant`` were generated from (built in-process), with
    ``sens_step`` and ``sens_control`` in ``directions`` directions; with one direction, also the
    forward kernels split from them (``sens_nominal``, ``control_nominal`` and the tangents' C)."""
    from derivation.controller import LawOptions  # noqa: PLC0415
    from derivation.sensitivity import build_sensitivity_functions, forward_kernels  # noqa: PLC0415

    options = manifest.load()["variants"][variant]["options"]
    fs = build_sensitivity_functions(variant, LawOptions(**options), directions=directions)
    return {**fs, **forward_kernels(variant, fs)} if directions == 1 else fs


class CasadiKernels:
    """The same CasADi functions evaluated in-process, one step at a time, with the C loop's logic (slow)."""

    name = "casadi"

    def evaluate(self, variant, kind, inputs, outputs):
        f = casadi_functions(variant_names()[variant])[list(KIND_INDEX)[kind]]
        results = f.call([np.reshape(np.asarray(a, dtype=float).ravel(), f.size_in(i), order="F")
                          for i, a in enumerate(inputs)])
        for out, res in zip(outputs, results):
            np.asarray(out).reshape(-1)[:] = np.asarray(res, dtype=float).ravel(order="F")

    def sens_rollout(self, *, variant, directions, settings, p, cost_params, xa, Sa, hold, Shold, dp, det_prev, n_steps,
                     step0, **rows):
        exogenous.check_row_arguments(rows, "sens_rollout")
        fs = casadi_functions(variant_names()[variant], directions)
        vectors = manifest.variant_layouts(variant_names()[variant])
        step, control = fs["sens_step"], fs["sens_control"]
        nxa, nx, nhold, cp = len(xa), len(vectors.state), len(hold), cost_params
        exo = whole_rows(rows, 2 * n_steps + 1)
        s = dict(zip(vectors.loop.names, np.asarray(settings, dtype=float).tolist()))
        h, theta_index, det_index = s["h"], int(s["theta_index"]), int(s["det_index"])
        theta_limit, theta_domain, det_threshold, det_sign_change = (s["theta_limit"], s["theta_domain"],
                                                                     s["det_threshold"], s["det_sign_change"])
        hold_every, flag, tau_start = int(s["hold_every"]), int(s["hold_flag_index"]), int(s["hold_tau_start"])
        applied_start, ntau = int(s["control_tau_hold_start"]), int(s["n_tau"])
        S = Sa.reshape(directions, nxa)
        SH = Shold.reshape(directions, nhold)
        D = dp.reshape(directions, -1)
        for i in range(n_steps):
            e0, e1, e2 = exo[2 * i], exo[2 * i + 1], exo[2 * i + 2]
            k = step0 + i
            if hold_every > 0 and k % hold_every == 0:
                y, Sy = control(xa[:nx], S[:, :nx].T, e0, p, hold, SH.T, D.T)
                y, Sy = np.asarray(y).ravel(), np.asarray(Sy)
                hold[flag] = 1.0
                SH[:, flag] = 0.0
                hold[tau_start:tau_start + ntau] = y[applied_start:applied_start + ntau]
                SH[:, tau_start:tau_start + ntau] = Sy[applied_start:applied_start + ntau, :].T
            xn, Sn, aux = step(xa, S.T, e0, e1, e2, p, hold, SH.T, h, D.T, cp)
            xn, Sn, aux = np.asarray(xn).ravel(), np.asarray(Sn), np.asarray(aux).ravel()
            det = float(aux[det_index])
            if math.isnan(det):
                return i, events.EV_NONFINITE
            if abs(det) < det_threshold or (det_sign_change and det_prev[0] * det < 0.0):
                det_prev[0] = det
                return i, events.EV_DET
            if not np.all(np.isfinite(xn)):
                return i, events.EV_NONFINITE
            if abs(xn[theta_index]) >= theta_domain:
                return i, events.EV_DIVERGED
            det_prev[0] = det
            xa[:] = xn
            S[:] = Sn.T
            if abs(xa[theta_index]) >= theta_limit:
                return i + 1, events.EV_THETA
        return n_steps, events.EV_NONE


@lru_cache(maxsize=None)
def get_kernels(name="compiled"):
    """The kernels by name: "compiled" (the C loop) or "casadi" (in-process, for checks)."""
    if name == "compiled":
        try:
            return CompiledKernels()
        except ImportError as exc:  # one line: the tuning has no in-process fallback that would be usable
            where = ("auvsim was imported from its source folder, which has no "
                     "compiled extension: run from outside it, or install in editable mode "
                     "(pip install --no-build-isolation -e .)") if manifest.from_source_tree() else \
                "reinstall with `pip install .` on a machine with a C compiler"
            raise AuvsimError(f"the tuning needs the compiled extension auvsim.tune._sensitivity ({exc}); "
                              f"{where}") from None
    if name == "casadi":
        return CasadiKernels()
    raise ArgumentError(f"unknown sensitivity backend {name!r}; allowed: compiled, casadi")


# --- a whole run ---------------------------------------------------------------------------------
@dataclass
class SensitivityResult:
    """Running costs of a run and their derivatives with respect to the parameters ``params``.

    Attributes
    ----------
    params : tuple of str
    p : ndarray
        The parameter vector of the run.
    snapshot_steps : ndarray of int (n_snapshots,)
    costs : ndarray (n_snapshots, len(COST))
        Cumulative running costs at the snapshot steps (held at the last accepted state after an event).
    dcosts : ndarray (n_snapshots, len(COST), len(params))
    x_final : ndarray (len(STATE),), S_final : ndarray (len(STATE), len(params))
        The last accepted state and its sensitivity.
    steps_done, n_total : int
    event : str or None
        The event that ended the run early.
    t_end : float
    """

    params: tuple
    p: np.ndarray
    snapshot_steps: np.ndarray
    costs: np.ndarray
    dcosts: np.ndarray
    x_final: np.ndarray
    S_final: np.ndarray
    steps_done: int
    n_total: int
    event: str | None
    t_end: float

    @property
    def completed(self):
        return self.event is None


@dataclass
class _Group:
    """One kernel call's worth of directions and its buffers."""

    columns: list
    xa: np.ndarray
    Sa: np.ndarray
    hold: np.ndarray
    Shold: np.ndarray
    dp: np.ndarray
    det_prev: np.ndarray


def direction_groups(n_params, threads):
    """The columns of each direction group: up to ``threads`` groups of whole vectors of ``LANES``
    directions (the last vector may be partly empty), as even as the vectors allow."""
    if threads < 1:
        raise ArgumentError(f"threads must be >= 1, not {threads}")
    vectors = math.ceil(n_params / LANES)
    n_groups = min(threads, vectors)
    groups, start = [], 0
    for g in range(n_groups):
        size = (vectors // n_groups + (1 if g < vectors % n_groups else 0)) * LANES
        groups.append(list(range(start, min(start + size, n_params))))
        start += size
    return groups


class _Setup:
    """What :func:`run` and :func:`adjoint` check and prepare from their arguments."""

    def __init__(self, scenario, params, cost_params, p, snapshot_steps):
        self.sc = sc = load_scenario(scenario)
        check_supported(sc)
        self.params = tuple(params)
        if not self.params:
            raise ArgumentError("no parameters to differentiate with respect to")
        if len(set(self.params)) != len(self.params):
            raise ArgumentError(f"a parameter is named twice in {list(self.params)}")
        self.cp = np.ascontiguousarray(cost_params, dtype=float)
        if self.cp.shape != (len(COST_PARAMS),):
            raise ArgumentError(f"cost_params needs {len(COST_PARAMS)} values ({', '.join(COST_PARAMS.names)})")
        self.p = np.ascontiguousarray(sc.param_vector() if p is None else p, dtype=float)
        self.layouts = sc.layouts  # the vectors of the variant's family
        self.seeds = seed_matrix(self.params, self.layouts.param)
        self.run = sc.run_inputs
        self.h = sc.integrator.h
        self.n_total = self.run.n_steps
        self.snaps = np.unique(np.r_[np.asarray(snapshot_steps, dtype=np.int64), self.n_total])
        if self.snaps[0] < 0 or self.snaps[-1] > self.n_total:
            raise ArgumentError(f"snapshot steps must lie in 0..{self.n_total}")
        self.vi = variant_names().index(sc.variant)
        self.nx, self.nc = len(self.layouts.state), len(COST)
        self.nxa = self.nx + self.nc
        self.x0 = np.r_[self.run.initial_state, np.zeros(self.nc)]

    def loop_arguments(self, first, n, exo):
        """The keyword arguments every sensitivity loop takes for a chunk of ``n`` steps from ``first``."""
        return dict(variant=self.vi, settings=self.run.settings, p=self.p, cost_params=self.cp, n_steps=n, step0=first,
                    **exo)

    def first_after(self, step, s):
        """Index of the first snapshot after ``step``, searching from ``s`` (snaps ends with n_total)."""
        while s < len(self.snaps) and self.snaps[s] <= step:
            s += 1
        return s

    def chunk_at(self, step, s, chunk_steps):
        """Steps of the chunk from ``step``: at most ``chunk_steps``, ending at the next snapshot (index ``s``)."""
        return int(min(chunk_steps, self.n_total - step, self.snaps[s] - step))

    def plan(self, chunk_steps):
        """The chunks of the whole horizon, ``(first step, steps, exo argument)``, in time order.

        Every snapshot is a chunk boundary.  The rows do not depend on the chunking, and the
        random processes advance in time order, so the rows are prepared here, once, for every
        pass over the run (the direction groups, the adjoint's backward sweep).
        """
        rows = ExoRows(self.sc, self.n_total)
        plan, step, s = [], 0, self.first_after(0, 0)
        while step < self.n_total:
            n = self.chunk_at(step, s, chunk_steps)
            plan.append((step, n, rows.chunk(step, n).arguments))
            step += n
            s = self.first_after(step, s)
        return plan

    def walk(self, plan, advance, keep):
        """Run ``advance(first, n, exo) -> (steps done, event code)`` over the chunks of ``plan`` in
        order, calling ``keep(i)`` at every snapshot ``i`` reached (after an event, at all the
        remaining ones: they hold the last accepted state).  Returns (steps done, event code, the
        chunks run as ``(first step, steps done, exo argument)``)."""
        done_steps, code, i, run = 0, 0, 0, []
        while i < len(self.snaps) and self.snaps[i] == 0:
            keep(i)
            i += 1
        for first, n, exo in plan:
            interrupts.check()  # Ctrl-C stops a run between chunks (auvsim.interrupts)
            done, code = advance(first, n, exo)
            run.append((first, done, exo))
            done_steps += done
            while i < len(self.snaps) and (self.snaps[i] <= done_steps or code):
                keep(i)
                i += 1
            if code:
                break
        return done_steps, code, run


def run(scenario, params, cost_params, *, p=None, snapshot_steps=(), threads=1, backend="compiled",
        chunk_steps=DEFAULT_CHUNK_STEPS, pool=None):
    """Integrate a scenario with the running costs and their sensitivities to ``params``.

    Parameters
    ----------
    scenario : Scenario or str
    params : sequence of str
        Names of the parameter layout of the scenario's family (``sc.layouts.param``; a tied name sets its
        followers too).
    cost_params : array_like (len(COST_PARAMS),)
        Settings of the cost integrands (:func:`auvsim.tune.objectives.cost_parameters`).
    p : array_like, optional
        The parameter vector (default: the scenario's).
    snapshot_steps : sequence of int
        Steps at which the cumulative costs and their sensitivities are kept (the last step is always kept).
    threads : int
        Threads over the direction groups: the parameters are split into up to ``threads``
        groups of whole vectors of ``LANES`` directions.
    backend : {"compiled", "casadi"}
    pool : concurrent.futures.Executor, optional
        Where the groups run (default: a pool of ``threads`` made for this call).

    Returns
    -------
    SensitivityResult
    """
    u = _Setup(scenario, params, cost_params, p, snapshot_steps)
    sc, params, kernels, seeds, h, n_total, snaps, nx, nc, nxa, x0 = (
        u.sc, u.params, get_kernels(backend) if isinstance(backend, str) else backend, u.seeds, u.h,
        u.n_total, u.snaps, u.nx, u.nc, u.nxa, u.x0)
    groups = []
    for cols in direction_groups(len(params), threads):
        nd = len(cols)
        groups.append(_Group(cols, x0.copy(), np.zeros((nd, nxa)), u.run.initial_hold.copy(),
                             np.zeros((nd, len(u.layouts.hold))), np.ascontiguousarray(seeds[cols]), np.zeros(1)))
    costs = np.empty((len(snaps), nc))
    dcosts = np.empty((len(snaps), nc, len(params)))

    # each direction group runs all chunks on its own, without waiting for the others at every chunk
    plan = u.plan(chunk_steps)

    def advance_all(g, first):
        """Run group ``g`` over the plan; keep its columns (and, for the first group, the costs) at
        the snapshots; return (steps done, event code)."""
        def keep(index):
            if first:
                costs[index] = g.xa[nx:]
            dcosts[index][:, g.columns] = g.Sa[:, nx:].T

        def advance(start, n, exo):
            return kernels.sens_rollout(**u.loop_arguments(start, n, exo), directions=len(g.columns), xa=g.xa,
                                        Sa=g.Sa, hold=g.hold, Shold=g.Shold, dp=g.dp, det_prev=g.det_prev)

        return u.walk(plan, advance, keep)[:2]

    own_pool = pool is None and threads > 1 and len(groups) > 1
    executor = ThreadPoolExecutor(min(threads, len(groups))) if own_pool else pool
    try:
        if executor is None or len(groups) == 1:
            outcomes = [advance_all(g, i == 0) for i, g in enumerate(groups)]
        else:
            futures = [executor.submit(advance_all, g, i == 0) for i, g in enumerate(groups)]
            outcomes = [f.result() for f in futures]
    finally:
        if own_pool:
            executor.shutdown()
    if any(o != outcomes[0] for o in outcomes):
        raise RuntimeError(f"direction groups disagree on the nominal run: {outcomes}")
    step, code = outcomes[0]
    event = events.CODE_NAMES[code] if code else None
    S_final = np.zeros((nx, len(params)))
    for g in groups:
        S_final[:, g.columns] = g.Sa[:, :nx].T
    return SensitivityResult(params=params, p=u.p, snapshot_steps=snaps, costs=costs, dcosts=dcosts,
                             x_final=groups[0].xa[:nx].copy(), S_final=S_final, steps_done=step, n_total=n_total,
                             event=event, t_end=sc.integrator.t_start + step * h)


# --- reverse mode --------------------------------------------------------------------------------
def adjoint(scenario, params, cost_params, weights_of, *, p=None, snapshot_steps=(), backend="compiled",
            chunk_steps=DEFAULT_CHUNK_STEPS):
    """The gradient of a function of the running costs by the adjoint (reverse-mode) sweep.

    A forward pass integrates the augmented state alone and keeps every step's
    state and hold; ``weights_of(result)`` then gives dJ/d(cumulative costs)
    at the snapshot steps; a backward pass over the kept steps, last to first,
    carries lambda = dJ/d xa through the transposed Jacobians of the very
    discrete steps (generated ``adj_step``, ``adj_control``) and accumulates
    dJ/dp for every parameter at once.  Its cost does not grow with the number
    of parameters (docs/tuning.md §8); :func:`run` gives the same gradient
    (and the full sensitivities) in forward mode.

    Parameters
    ----------
    scenario, params, cost_params, p, snapshot_steps, chunk_steps
        As for :func:`run`.
    weights_of : callable
        ``weights_of(result) -> (value, weights)``, with ``result`` the
        :class:`SensitivityResult` of the forward pass (``dcosts`` and
        ``S_final`` None) and ``weights`` of shape ``result.costs.shape``: the
        derivative of the objective with respect to every cumulative cost at
        every snapshot.
    backend : {"compiled"}
        The C loop (the adjoint has no in-process twin; it is checked against
        the forward mode).

    Returns
    -------
    (SensitivityResult, value, ndarray (len(params),))
        The forward pass, the objective and its gradient with respect to ``params``.
    """
    if backend != "compiled":
        raise ArgumentError(f"the adjoint runs on the compiled kernels only, not {backend!r}")
    u = _Setup(scenario, params, cost_params, p, snapshot_steps)
    kernels = get_kernels("compiled")
    sc, snaps, nx = u.sc, u.snaps, u.nx
    nhold = len(u.layouts.hold)
    traj = np.empty((u.n_total, u.nxa))
    held = np.empty((u.n_total, nhold))
    prior = np.empty((u.n_total, nhold))
    xa, hold, det_prev = u.x0.copy(), u.run.initial_hold.copy(), np.zeros(1)
    costs = np.empty((len(snaps), u.nc))

    def keep(index):
        costs[index] = xa[nx:]

    def advance(first, n, exo):
        return kernels.aug_rollout(**u.loop_arguments(first, n, exo), xa=xa, hold=hold, det_prev=det_prev,
                                   traj=traj[first:first + n], held=held[first:first + n], prior=prior[first:first + n])

    # the chunks run, (first step, steps done, exo argument), are those of the backward pass
    step, code, chunks = u.walk(u.plan(chunk_steps), advance, keep)
    event = events.CODE_NAMES[code] if code else None
    result = SensitivityResult(params=u.params, p=u.p, snapshot_steps=snaps, costs=costs, dcosts=None,
                               x_final=xa[:nx].copy(), S_final=None, steps_done=step, n_total=u.n_total,
                               event=event, t_end=sc.integrator.t_start + step * u.h)
    value, weights = weights_of(result)
    weights = np.asarray(weights, dtype=float)
    if weights.shape != costs.shape:
        raise ArgumentError(f"weights_of gave weights of shape {weights.shape}; expected {costs.shape}")
    lam_xa, lam_hold, grad_p = np.zeros(u.nxa), np.zeros(nhold), np.zeros(len(u.layouts.param))

    def seed(at):
        # snapshots after an event hold the costs of the last accepted state (xa after `step` steps)
        for i, k in enumerate(snaps):
            if min(int(k), step) == at:
                lam_xa[nx:] += weights[i]

    seed(step)
    for first, done, exo in reversed(chunks):
        interrupts.check()
        if done:
            exo = exogenous.arguments_for_steps(exo, done)  # a run that ended inside the chunk: its rows
            kernels.adj_sweep(**u.loop_arguments(first, done, exo), lam_xa=lam_xa, lam_hold=lam_hold, grad_p=grad_p,
                              traj=traj[first:first + done], held=held[first:first + done],
                              prior=prior[first:first + done])
        if first < step:
            seed(first)
    # d J / d theta_j: the sum of dJ/dp over the entries theta_j sets (in order, not by a BLAS kernel)
    gradient = np.array([sum(float(grad_p[e]) for e in np.flatnonzero(row)) for row in u.seeds])
    return result, value, gradient

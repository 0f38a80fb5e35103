"""``auvsim tune``: gains (and any controller parameter) tuned by L-BFGS-B with exact gradients.

The objective (:mod:`auvsim.tune.objectives`) and its gradient come from one run
with forward sensitivities (:mod:`auvsim.tune.sensitivity`) per condition.  With
``conditions`` (a campaign file's ``[vary]`` / ``[grid]`` design,
:mod:`auvsim.campaign`) the objective is the mean over a sample of conditions,
evaluated on threads; the tuned parameters are then validated on a second,
independent sample of the same design (another seed).  The optimiser works on
the parameters relative to their starting values (theta / theta0), within
bounds (scipy's L-BFGS-B, bounded quasi-Newton).  docs/tuning.md describes the
method and what it found.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import re
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from .. import interrupts, manifest, scenario
from ..core import metrics
from ..exceptions import ArgumentError
from . import objectives, sensitivity

#: Default bounds relative to the starting value: theta0 / 4 .. 4 theta0.
DEFAULT_RELATIVE_BOUNDS = (0.25, 4.0)
_NUMBER = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?\Z")
#: The right-angle corners of the Section 5 reference (where the paper claims E within 2 m).
RIGHT_ANGLE_CORNERS = ("b", "c", "d", "e", "f")


def parameter_keys():
    """Tunable parameter name -> (dotted-key parts, element index or None) of the scenario it sets.

    The controller's gains and constants, the input limits and the controller's model of the
    vehicle (``model_*``); not the plant itself, nor the actuators.
    """
    out = {}
    for cls in (scenario.Controller, scenario.Limits):
        for f in dataclasses.fields(cls):
            names = f.metadata.get("params") if f.metadata else None
            for i, name in enumerate(names or ()):
                out[name] = ((cls.SECTION, f.name), i if len(names) > 1 else None)
    for f in dataclasses.fields(scenario.Vehicle):
        out[f"model_{f.name}"] = (("controller", "model", f.name), None)
    return out


def family_uses(sc, name):
    """Whether the variant of ``sc`` reads the parameter ``name`` (the manifest's ``params_read``: its closed
    loop depends on it structurally), so that its gradient can be other than zero."""
    return name in manifest.params_read(sc.variant)


def _checked_arguments(sc, names, maxiter, ftol):
    """The tuned ``names`` (:func:`_checked_names`, each read by the family of ``sc``), with ``maxiter`` and
    ``ftol`` checked."""
    names = _checked_names(names, sc.layouts.param)
    if isinstance(maxiter, bool) or not isinstance(maxiter, (int, np.integer)) or maxiter < 1:
        raise ArgumentError(f"maxiter must be a positive integer, got {maxiter!r}")
    if not isinstance(ftol, (int, float, np.floating)) or not 0 < ftol < 1:
        raise ArgumentError(f"ftol must be a number in (0, 1) (a relative reduction), got {ftol!r}")
    unused = [n for n in names if not family_uses(sc, n)]
    if unused:
        raise ArgumentError(f"--params: {', '.join(unused)} {'is' if len(unused) == 1 else 'are'} not used by the "
                            f"{sc.controller.family!r} family of {sc.name!r}: its gradient is zero")
    return names


def parse_params(text, param_layout=None):
    """Parameter names from ``"k1,k2,A_u"`` (checked against the tunable names of ``param_layout``, the
    scenario's family's parameter layout; default the paper's)."""
    keys = parameter_keys()
    names = tuple(n.strip() for n in str(text).split(",") if n.strip())
    if not names:
        raise ArgumentError("--params: expected comma-separated parameter names, e.g. k1,k2,A_u")
    for n in names:
        sensitivity.check_parameter_name(n, param_layout)
        if n not in keys:
            raise ArgumentError(f"--params: {n!r} is not a tunable parameter; tunable: {', '.join(keys)}")
    if len(set(names)) != len(names):
        raise ArgumentError(f"--params: a name is given twice in {list(names)}")
    return names


def _checked_names(names, param_layout=None):
    """``names`` of :func:`tune` as a tuple of tunable parameter names (a string is refused: it would be
    iterated by character)."""
    if isinstance(names, str) or not all(isinstance(n, str) for n in names):
        raise ArgumentError(f"names must be a sequence of parameter names such as ('k1', 'k2'), got {names!r} "
                            "(parse_params('k1,k2') reads a comma-separated string)")
    return parse_params(",".join(names), param_layout)


def parse_bounds(text, names, theta0):
    """Bounds per parameter from ``"k1=0.5:8,k2=0.1:2"``; the others take theta0 x (1/4 .. 4)."""
    lo, hi = DEFAULT_RELATIVE_BOUNDS
    bounds = {n: (lo * t, hi * t) if t > 0 else (None, None) for n, t in zip(names, theta0)}
    for part in (text or "").split(","):
        if not part.strip():
            continue
        name, _, span = part.partition("=")
        name = name.strip()
        if name not in names:
            raise ArgumentError(f"--bounds: {name!r} is not one of the tuned --params {', '.join(names)}")
        low, sep, high = span.partition(":")
        if not sep or not _NUMBER.match(low.strip()) or not _NUMBER.match(high.strip()):
            raise ArgumentError(f"--bounds: {part.strip()!r}: expected name=low:high with two numbers")
        low, high = float(low), float(high)
        if not (math.isfinite(low) and math.isfinite(high)):
            raise ArgumentError(f"--bounds: {part.strip()!r}: the bounds must be finite numbers")
        if not low < high:
            raise ArgumentError(f"--bounds: {part.strip()!r}: low must be below high")
        bounds[name] = (low, high)
    for n, t in zip(names, theta0):
        low, high = bounds[n]
        if low is None or not low <= t <= high:
            raise ArgumentError(f"--bounds: the starting value {t:g} of {n!r} is outside its bounds {bounds[n]}")
    return bounds


def scenario_changes(names, theta, sc):
    """The scenario changes ({section: {key: value}}) that set the parameters ``names`` to ``theta``."""
    keys = parameter_keys()
    changes = {}
    for name, value in zip(names, theta):
        parts, index = keys[name]
        table = changes
        for part in parts[:-1]:
            table = table.setdefault(part, {})
        if index is None:
            table[parts[-1]] = float(value)
        else:
            current = table.get(parts[-1]) or list(getattr(getattr(sc, parts[0]), parts[1]))
            current[index] = float(value)
            table[parts[-1]] = current
            if name in sensitivity.TIED:  # D_j = B_j
                follower = sensitivity.TIED[name][1]
                fparts, findex = keys[follower]
                fcurrent = table.get(fparts[-1]) or list(getattr(getattr(sc, fparts[0]), fparts[1]))
                fcurrent[findex] = float(value)
                table[fparts[-1]] = fcurrent
    return changes


# --- conditions -----------------------------------------------------------------------------------
def conditions(sc, campaign_path, *, seed=None, samples=None):
    """Scenarios of ``sc`` under the conditions of a campaign file's design (its base replaced by ``sc``).

    The draws are the campaign's (:mod:`auvsim.campaign.design`), with its seed or ``seed``; the
    ``[compare]`` settings are not used (the tuned scenario is the setting).
    """
    from ..campaign import design, spec  # noqa: PLC0415

    camp = spec.load(campaign_path)
    if camp.compare:
        raise ArgumentError(f"{campaign_path}: [compare] is not used by tuning (the tuned scenario is the setting); "
                            "remove it")
    camp = dataclasses.replace(camp, base_raw=copy.deepcopy(sc.raw), base_source=sc.source,
                               seed=camp.seed if seed is None else int(seed),
                               samples=camp.samples if samples is None else int(samples))
    out = []
    for run in design.plan(camp).runs:
        table = design.scenario_table(camp, run)
        out.append(scenario.from_dict(table, source=f"{campaign_path} condition {run.condition}"))
    return out


# --- the problem ----------------------------------------------------------------------------------
@dataclass
class Evaluation:
    theta: np.ndarray
    value: float
    gradient: np.ndarray
    terms: dict
    completed: int
    t_end_min: float


class Problem:
    """The mean objective over conditions, as a function of the tuned parameters (with its gradient)."""

    def __init__(self, scenarios, names, objective, threads=1, gradient="forward"):
        self.scenarios, self.names, self.objective = list(scenarios), tuple(names), objective
        self.threads = max(1, int(threads))
        if gradient not in objectives.GRADIENT_MODES:
            raise ArgumentError(f"gradient {gradient!r}; allowed: {', '.join(objectives.GRADIENT_MODES)}")
        self.gradient = gradient
        for sc in self.scenarios:
            sensitivity.check_supported(sc)
        self.base_p = [sc.param_vector() for sc in self.scenarios]
        self.evaluations = 0
        self.log = []  # every evaluation: theta, value, how far the runs got and what ended them

    def evaluate(self, theta, pool=None):
        def one(i):
            p = sensitivity.apply_parameters(self.base_p[i], self.names, theta, self.scenarios[i].layouts.param)
            threads = self.threads if len(self.scenarios) == 1 else 1
            return objectives.value_and_gradient(self.objective, self.scenarios[i], self.names, p=p, threads=threads,
                                                 mode=self.gradient)

        if pool is not None and len(self.scenarios) > 1:
            values = list(pool.map(one, range(len(self.scenarios))))
        else:
            values = [one(i) for i in range(len(self.scenarios))]
        self.evaluations += 1
        self.log.append({"theta": [float(t) for t in theta], "value": float(np.mean([v.value for v in values])),
                         "t_end": [v.t_end for v in values], "events": [v.result.event for v in values]})
        terms = {k: float(np.mean([v.terms[k] for v in values])) for k in values[0].terms}
        return Evaluation(theta=np.array(theta, dtype=float), value=float(np.mean([v.value for v in values])),
                          gradient=np.mean([v.gradient for v in values], axis=0), terms=terms,
                          completed=sum(v.completed for v in values), t_end_min=min(v.t_end for v in values))


@dataclass
class TuneResult:
    """What :func:`tune` found.

    Attributes
    ----------
    names, theta0, theta, bounds
    history : list of dict
        One entry per L-BFGS-B iteration (and the start): value, terms, gradient norm, theta.
    start, best : Evaluation
        After a Ctrl-C (or SIGTERM), ``best`` is the best iteration reached and ``extra["interrupted"]`` the
        signal number (None otherwise); a Ctrl-C before the start is evaluated raises
        :class:`auvsim.interrupts.Interrupted`.
    message : str
    success : bool
    evaluations : int
    wall_s : float
    """

    names: tuple
    theta0: np.ndarray
    theta: np.ndarray
    bounds: dict
    history: list
    start: Evaluation
    best: Evaluation
    message: str
    success: bool
    evaluations: int
    wall_s: float
    objective: objectives.Objective = None
    extra: dict = field(default_factory=dict)


def tune(sc, names, objective, *, bounds=None, scenarios=None, maxiter=30, ftol=1e-6, threads=2, log=None,
         gradient="forward"):
    """Minimise ``objective`` over the parameters ``names`` of ``sc`` (or the mean over ``scenarios``).

    Parameters
    ----------
    sc : Scenario
        The scenario whose parameters are tuned (the starting values are its own).
    names : tuple of str
    objective : objectives.Objective
    bounds : dict name -> (low, high), optional
    scenarios : list of Scenario, optional
        Conditions to average over (:func:`conditions`); default ``[sc]``.
    maxiter : int
        L-BFGS-B iterations.
    ftol : float
        Stop when an iteration lowers the objective by less than this, relatively (L-BFGS-B's ``ftol``;
        scipy's default 2.2e-9 spends many line-search runs on the small jumps of §2 of docs/tuning.md).
    threads : int
        Threads over conditions (or over the direction groups of a single scenario).
    log : callable, optional
        Called with one line per iteration.
    gradient : {"forward", "adjoint"}
        How the gradient is computed (:func:`auvsim.tune.objectives.value_and_gradient`): the same numbers
        to rounding; the adjoint's cost does not grow with the number of parameters (docs/tuning.md §8).
    """
    from scipy.optimize import minimize  # noqa: PLC0415

    names = _checked_arguments(sc, names, maxiter, ftol)
    started = time.perf_counter()
    p0 = sc.param_vector()
    theta0 = np.array([p0[sc.layouts.param.index(n)] for n in names])
    if bounds is None:
        bounds = parse_bounds("", names, theta0)
    problem = Problem(scenarios or [sc], names, objective, threads=threads, gradient=gradient)
    history, cache = [], {}
    pool = ThreadPoolExecutor(problem.threads) if problem.threads > 1 and len(problem.scenarios) > 1 else None

    def evaluate(z):
        key = tuple(np.asarray(z, dtype=float))
        if key not in cache:
            cache.clear()
            cache[key] = problem.evaluate(theta0 * np.asarray(z), pool)
        return cache[key]

    def fun(z):
        e = evaluate(z)
        if not math.isfinite(e.value) or not np.all(np.isfinite(e.gradient)):
            return 1e10, np.zeros_like(z)
        return e.value, e.gradient * theta0  # d/dz = d/dtheta * theta0

    def record(z, iteration):
        e = evaluate(z)
        history.append({"iteration": iteration, "value": e.value, "terms": e.terms,
                        "gradient_norm": float(np.linalg.norm(e.gradient * theta0)),
                        "theta": dict(zip(names, map(float, e.theta))), "completed": e.completed,
                        "t_end_min": e.t_end_min, "evaluations": problem.evaluations,
                        "wall_s": time.perf_counter() - started})
        if log:
            terms = ", ".join(f"{k} {v:.4g}" for k, v in e.terms.items())
            log(f"iteration {iteration:3d}: objective {e.value:.6g} ({terms}); "
                f"|grad| {history[-1]['gradient_norm']:.3g}; {problem.evaluations} evaluations")

    z0 = np.ones(len(names))
    recorded = []  # the evaluations of the iterations, for the best one after a Ctrl-C
    try:
        # a Ctrl-C stops the run in progress within a chunk; the tuning keeps its best iteration
        with interrupts.deferred(raise_at_end=False):
            start = evaluate(z0)
            recorded.append(start)
            record(z0, 0)
            zb = [(b[0] / t, b[1] / t) for b, t in zip((bounds[n] for n in names), theta0)]

            def callback(z):
                recorded.append(evaluate(z))
                record(z, len(history))

            res = minimize(fun, z0, jac=True, method="L-BFGS-B", bounds=zb, callback=callback,
                           options={"maxiter": int(maxiter), "ftol": float(ftol)})
            best = evaluate(res.x)
            if best.value > start.value:  # never report a worse point than the start
                best = start
            message, success, stopped = str(res.message), bool(res.success), None
    except interrupts.Interrupted as exc:
        if not recorded:  # not even the start was evaluated: nothing to keep
            raise
        best = min(recorded, key=lambda e: e.value if math.isfinite(e.value) else math.inf)
        message = f"interrupted ({interrupts.signal_name(exc.signum)}) after {len(history) - 1} iterations"
        success, stopped = False, exc.signum
    finally:
        if pool is not None:
            pool.shutdown()
    return TuneResult(names=tuple(names), theta0=theta0, theta=best.theta, bounds=bounds, history=history,
                      start=recorded[0], best=best, message=message, success=success,
                      evaluations=problem.evaluations, wall_s=time.perf_counter() - started, objective=objective,
                      extra={"evaluations": problem.log, "interrupted": stopped})


# --- metrics before and after -----------------------------------------------------------------------
#: The rows of the before/after table: (label, function of the flat metrics).
def _worst_right_angle(flat):
    values = [flat["corner_E_max"].get(c, math.nan) for c in RIGHT_ANGLE_CORNERS if c in flat["corner_E_max"]]
    return max(values) if values and all(math.isfinite(v) for v in values) else math.nan


METRIC_ROWS = (
    ("completed", "fraction of the runs that complete", lambda f: float(f["completed"])),
    ("t_end", "t_end [s]", lambda f: f["t_end"]),
    ("corner_E_max_b_f", "worst E at corners b-f [m]", _worst_right_angle),
    ("corner_E_max_all", "worst E at any corner [m]",
     lambda f: max(f["corner_E_max"].values()) if f["corner_E_max"] else math.nan),
    ("E_rms", "RMS of E [m]", lambda f: f["E_rms"]),
    ("E_max_after_100s", "max E after 100 s [m]", lambda f: f["E_max_after_100s"]),
    ("tau_u_peak_commanded", "peak |tau_u| commanded [N]", lambda f: f["tau_u_peak_commanded"]),
    ("tau_q_peak_commanded", "peak |tau_q| commanded [N m]", lambda f: f["tau_q_peak_commanded"]),
    ("tau_r_peak_commanded", "peak |tau_r| commanded [N m]", lambda f: f["tau_r_peak_commanded"]),
    ("time_beyond_limits", "time beyond the limits, u+q+r [s]",
     lambda f: sum(f[f"tau_{a}_time_beyond_limit_s"] for a in "uqr")),
    ("theta_max_deg", "max |theta| [deg]", lambda f: f["theta_max_deg"]),
    ("decoupling_det_min", "min det(I - G)", lambda f: f["decoupling_det_min"]),
)


def run_metrics(scenarios, names, theta, threads=2):
    """Flat metrics (``METRIC_ROWS``) of plain runs of ``scenarios`` with the parameters set to ``theta``."""
    from ..core import simulation  # noqa: PLC0415

    def one(sc):
        tuned = sc.updated(scenario_changes(names, theta, sc))
        ds = simulation.simulate(tuned, record_every=10**9, progress=False)
        flat = metrics.flatten(metrics.compute(ds, tuned))
        return {key: fn(flat) for key, _, fn in METRIC_ROWS}

    if threads > 1 and len(scenarios) > 1:
        with ThreadPoolExecutor(threads) as pool:
            return list(pool.map(one, scenarios))
    return [one(sc) for sc in scenarios]


def summarize(rows):
    """Mean and worst (max; min for 'completed' and det) of every metric over the runs."""
    out = {}
    for key, label, _ in METRIC_ROWS:
        values = np.array([r[key] for r in rows], dtype=float)
        finite = values[np.isfinite(values)]
        worst = (np.min if key in ("completed", "t_end", "decoupling_det_min") else np.max)
        out[key] = {"label": label, "mean": float(np.mean(finite)) if finite.size else math.nan,
                    "worst": float(worst(finite)) if finite.size else math.nan, "runs": int(values.size),
                    "finite": int(finite.size)}
    return out


def objective_value(objective, scenarios, names, theta, threads=2):
    """The objective's mean over ``scenarios`` at ``theta`` (and its terms)."""
    problem = Problem(scenarios, names, objective, threads=threads)
    pool = ThreadPoolExecutor(threads) if threads > 1 and len(scenarios) > 1 else None
    try:
        return problem.evaluate(np.asarray(theta, dtype=float), pool)
    finally:
        if pool is not None:
            pool.shutdown()

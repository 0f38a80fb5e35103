"""Tuning objectives by name, with weights: functions of the running costs and their gradients.

An objective is a weighted sum of named terms (:data:`TERMS`), given as text
``"corner_pnorm=1,input_energy=0.1"`` (a name alone has weight 1).  The text
is parsed against the list of names, never evaluated.  Every term is a smooth
function of the cumulative running costs that :func:`auvsim.tune.sensitivity.run`
carries as extra states (``derivation/sensitivity.py``), taken at the start
and end of the run and at the corners, so its gradient follows by the chain
rule from the costs' sensitivities.  How the non-smooth parts are treated,
and what the gradient means there, is in docs/tuning.md §2.

Terms (t0 and T the start and end of the horizon; windows from each corner to
the next, as in :func:`auvsim.core.metrics.corner_windows`):

- ``tracking``: ``(1 / (T - t0)) int E^2 dt``, m^2 (mean square position error).
- ``corner_pnorm``: mean over the corner windows w of ``((1 / |w|) int_w E^P dt)^(1/P)``, m:
  a smooth maximum of E in each window (the p-norm tends to the maximum as P grows).
- ``corner_lse``: mean over the windows of ``shift + (1/beta) log((1/|w|) int_w exp(beta (E - shift)) dt)``, m
  (log-sum-exp; tends to the maximum as beta grows).
- ``input_energy``: ``(1 / (T - t0)) int sum_j (tau_j / tau_scale_j)^2 dt`` of the applied inputs, 1.
- ``beyond_limits``: ``int sum_j s((|tau_cmd,j| - tau_max,j) / (width tau_max,j)) dt``, s: the time the commands
  spend beyond their limits, the indicator replaced by a logistic step s of relative width ``beyond_width``.
- ``det_margin``: ``(1 / (T - t0)) int max(0, 1 - |det(I - G)| / det_margin)^2 dt``, 1: a barrier that keeps
  ``|det(I - G)|`` of the exact law away from zero (docs/law.md §5).

A run that an event ends early adds ``incomplete_weight`` (T - t_end) / (T - t0),
which is piecewise constant in the parameters (zero gradient): it makes an
early end costly for the optimiser's line search without pretending to a
derivative (docs/tuning.md §2).
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field

import numpy as np

from ..exceptions import ArgumentError
from .sensitivity import COST, COST_PARAMS

__all__ = ["GRADIENT_MODES", "TERMS", "Objective", "evaluate", "parse", "value_and_gradient"]

#: Term name -> (unit, description).
TERMS = {
    "tracking": ("m^2", "mean of E^2 over the run"),
    "corner_pnorm": ("m", "p-norm of E over each corner window, averaged over the corners"),
    "corner_lse": ("m", "log-sum-exp of E over each corner window, averaged over the corners"),
    "input_energy": ("1", "mean of sum_j (tau_j / tau_scale_j)^2 of the applied inputs"),
    "beyond_limits": ("s", "time the commands spend beyond their limits (smoothed)"),
    "det_margin": ("1", "mean of max(0, 1 - |det(I - G)| / det_margin)^2"),
}
#: Scale of each input channel in ``input_energy`` where the scenario has no limit: the default
#: scenario's limits (docs/default_scenario.md, D7), N, N m, N m.
DEFAULT_TAU_SCALE = (500.0, 100.0, 200.0)
_NAME = re.compile(r"[a-z_]+\Z")
#: The largest p of corner_pnorm: E^p stays finite up to E = 1e4 m (1e4**64 = 1e256).
MAX_P_NORM = 64.0
#: The largest beta of corner_lse [1/m]: 1/beta is its resolution in E (1 mm here; beyond, the term is the
#: largest E to rounding and exp(beta (E - shift)) overflows for E 0.7 m above the shift).
MAX_LSE_BETA = 1e3
#: The ranges :func:`cost_parameters` holds the settings to: name -> (low, high, whether low itself is refused);
#: the others (``lse_shift``, ``tau_scale``, ``incomplete_weight``) are any number (docs/objective_reference.rst).
SETTING_RANGES = {"p_norm": (2.0, MAX_P_NORM, False), "lse_beta": (0.0, MAX_LSE_BETA, True),
                  "beyond_width": (0.0, math.inf, True), "det_margin": (0.0, math.inf, True)}
_NUMBER = re.compile(r"[+]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?\Z")


@dataclass(frozen=True)
class Objective:
    """A weighted sum of terms and the settings of their integrands.

    Attributes
    ----------
    weights : tuple of (str, float)
        Term name and weight, in the order given.
    p_norm : float
        Exponent P of ``corner_pnorm`` (>= 2).
    lse_beta, lse_shift : float
        beta (1/m) and shift (m) of ``corner_lse``.
    tau_scale : tuple of 3 floats or None
        Scales of ``input_energy`` (default: the scenario's finite limits, else :data:`DEFAULT_TAU_SCALE`).
    beyond_width : float
        Relative width of the logistic step of ``beyond_limits``.
    det_margin : float
        ``|det(I - G)|`` below which ``det_margin`` grows.
    incomplete_weight : float
        Added per unit fraction of the horizon a run does not complete.
    corners : tuple of str or None
        Labels of the reference's corners whose windows the corner terms average over (None: every corner
        inside the horizon).
    """

    weights: tuple
    p_norm: float = 8.0
    lse_beta: float = 4.0
    lse_shift: float = 2.0
    tau_scale: tuple = None
    beyond_width: float = 0.05
    det_margin: float = 0.05
    incomplete_weight: float = 100.0
    corners: tuple = field(default=None)

    @property
    def names(self):
        """The term names, in the order given."""
        return tuple(n for n, _ in self.weights)

    def describe(self):
        """The objective as text: ``"1 corner_pnorm + 0.1 input_energy"``."""
        return " + ".join(f"{w:g} {n}" for n, w in self.weights)


def parse(text, **settings):
    """An :class:`Objective` from ``"name[=weight],..."`` (names from :data:`TERMS`, weights >= 0).

    Parameters
    ----------
    text : str
        Comma-separated terms, each a name of :data:`TERMS` with an optional ``=weight`` (a finite number
        >= 0; default 1), each term at most once and at least one weight > 0 (``"tracking,corner_pnorm=0.5"``).
    **settings
        Other fields of :class:`Objective` (``p_norm``, ``lse_beta``, ``det_margin``, ...); the others keep
        their defaults.  They are checked when the objective is used (``cost_parameters``), not here.

    Returns
    -------
    Objective

    Raises
    ------
    ArgumentError
        Naming the part of the text that is wrong and what is allowed, or a setting that does not exist.
    """
    if not isinstance(text, str) or not text.strip():
        raise ArgumentError(f"--objective: expected name[=weight],... with names from {', '.join(TERMS)}")
    weights = []
    for part in text.split(","):
        name, _, weight = part.strip().partition("=")
        name = name.strip()
        if not _NAME.match(name) or name not in TERMS:
            raise ArgumentError(f"--objective: unknown term {name!r}; allowed: {', '.join(TERMS)}")
        if name in dict(weights):
            raise ArgumentError(f"--objective: term {name!r} given twice")
        value = 1.0
        if "=" in part:
            if not _NUMBER.match(weight.strip()) or not math.isfinite(float(weight)):
                raise ArgumentError(f"--objective: weight {weight.strip()!r} of {name!r} is not a finite "
                                    "non-negative number")
            value = float(weight)
        weights.append((name, value))
    if not any(value > 0 for _, value in weights):
        raise ArgumentError(f"--objective: every weight of {text.strip()!r} is 0: there is nothing to minimise")
    known = [f.name for f in dataclasses.fields(Objective) if f.name != "weights"]
    unknown = sorted(set(settings) - set(known))
    if unknown:
        raise ArgumentError(f"objective setting {unknown[0]!r} does not exist; allowed: {', '.join(known)}")
    return Objective(weights=tuple(weights), **settings)


def cost_parameters(objective, sc):
    """The cost-parameter vector (``COST_PARAMS`` order) of an objective for a scenario."""
    if not 2 <= objective.p_norm <= MAX_P_NORM:
        raise ArgumentError(f"p_norm must be in [2, {MAX_P_NORM:g}] (E^P is smooth at E = 0 from 2; beyond "
                            f"{MAX_P_NORM:g}, E^P of a metre-sized error overflows), got {objective.p_norm!r}")
    for name in ("lse_beta", "beyond_width", "det_margin"):
        if not 0 < getattr(objective, name) < math.inf:
            raise ArgumentError(f"{name} must be a finite number > 0, got {getattr(objective, name)!r}")
    if objective.lse_beta > MAX_LSE_BETA:
        raise ArgumentError(f"lse_beta must be at most {MAX_LSE_BETA:g} 1/m (1/beta is the resolution of corner_lse in E), "
                            f"got {objective.lse_beta!r}")
    scale = objective.tau_scale
    if scale is None:
        scale = tuple(t if math.isfinite(t) else d for t, d in zip(sc.limits.tau_max, DEFAULT_TAU_SCALE))
    values = {"p_norm": objective.p_norm, "lse_beta": objective.lse_beta, "lse_shift": objective.lse_shift,
              "tau_scale_u": scale[0], "tau_scale_q": scale[1], "tau_scale_r": scale[2],
              "beyond_width": objective.beyond_width, "det_margin": objective.det_margin}
    return np.array([values[n] for n in COST_PARAMS.names])


def windows(objective, sc):
    """(label, first step, stop step) of every corner window inside the horizon."""
    from ..core import metrics, monitor  # noqa: PLC0415  (xarray: imported when used, not by --help)

    corners = sc.trajectory.corners
    if objective.corners is not None:
        corners = tuple(c for c in corners if c[0] in objective.corners)
    n_total = monitor.first_step_at(sc, sc.integrator.t_final)
    out = []
    for label, start, stop in metrics.corner_windows(corners, sc.integrator.t_final):
        a, b = monitor.first_step_at(sc, start), min(monitor.first_step_at(sc, stop), n_total)
        if b > a:
            out.append((label, a, b))
    return out


def snapshot_steps(objective, sc):
    """The steps at which the objective needs the cumulative costs."""
    steps = {0}
    if any(n.startswith("corner_") for n in objective.names):
        wins = windows(objective, sc)
        if not wins:
            raise ArgumentError(f"scenario {sc.name!r} has no corner inside its horizon: the corner terms need one")
        for _, a, b in wins:
            steps |= {a, b}
    return sorted(steps)


@dataclass
class Value:
    """An objective's value, its gradient and its terms."""

    value: float
    gradient: np.ndarray
    terms: dict
    completed: bool
    t_end: float


def evaluate(objective, sc, result):
    """The objective of a :class:`~auvsim.tune.sensitivity.SensitivityResult` and its gradient wrt ``result.params``.

    Parameters
    ----------
    objective : Objective
        The terms and their weights.
    sc : Scenario
        The scenario that was run: its step, horizon and corners (the corner windows).
    result : auvsim.tune.sensitivity.SensitivityResult
        A forward run with sensitivities (:func:`auvsim.tune.sensitivity.run`) whose snapshots include
        ``snapshot_steps(objective, sc)``.

    Returns
    -------
    Value
        ``value`` (the weighted sum of the terms plus ``incomplete_weight`` times the fraction of the horizon
        not run), ``gradient`` (with respect to ``result.params``), ``terms`` (each term's value, unweighted,
        and ``incomplete``), ``completed`` and ``t_end``.
    """
    steps = list(result.snapshot_steps)
    h, t0 = sc.integrator.h, sc.integrator.t_start
    span = sc.integrator.t_final - t0

    def at(step, channel):
        i = steps.index(step)
        c = COST.index(channel)
        return result.costs[i, c], result.dcosts[i, c]

    def integral(channel, a, b):
        (va, ga), (vb, gb) = at(a, channel), at(b, channel)
        return vb - va, gb - ga

    n_total = result.n_total
    terms, total, grad = {}, 0.0, np.zeros(len(result.params))
    for name, weight in objective.weights:
        if name in ("tracking", "input_energy", "det_margin"):
            channel = {"tracking": "cost_E2", "input_energy": "cost_input_energy",
                       "det_margin": "cost_det_margin"}[name]
            v, g = integral(channel, 0, n_total)
            v, g = v / span, g / span
        elif name == "beyond_limits":
            v, g = integral("cost_beyond", 0, n_total)
        else:
            vs, gs = [], []
            for _, a, b in windows(objective, sc):
                length = (b - a) * h
                if name == "corner_pnorm":
                    P = objective.p_norm
                    m, dm = integral("cost_E_pow", a, b)
                    m, dm = m / length, dm / length
                    if m <= 0:  # the run ended before this window: E^P integrates to 0 there
                        vs.append(0.0)
                        gs.append(np.zeros_like(dm))
                        continue
                    m = float(m)  # Python's ** is the C library's pow (NumPy's may not be: auvsim.libm)
                    vs.append(m ** (1 / P))
                    gs.append(m ** (1 / P - 1) / P * dm)
                else:
                    beta, shift = objective.lse_beta, objective.lse_shift
                    m, dm = integral("cost_E_exp", a, b)
                    m, dm = m / length, dm / length
                    if m <= 0:
                        vs.append(0.0)
                        gs.append(np.zeros_like(dm))
                        continue
                    vs.append(shift + math.log(float(m)) / beta)
                    gs.append(dm / (beta * m))
            v, g = float(np.mean(vs)), np.mean(gs, axis=0)
        terms[name] = float(v)
        total += weight * v
        grad = grad + weight * np.asarray(g)
    incomplete = (n_total - result.steps_done) / n_total if n_total else 0.0
    terms["incomplete"] = incomplete
    total += objective.incomplete_weight * incomplete
    return Value(value=float(total), gradient=grad, terms=terms, completed=result.completed, t_end=result.t_end)


def value_and_gradient(objective, sc, params, *, p=None, threads=1, backend="compiled", pool=None, mode="forward"):
    """Run ``sc`` (with the parameter vector ``p``, default its own) with sensitivities to ``params`` and
    return the objective's :class:`Value` (the run's :class:`~auvsim.tune.sensitivity.SensitivityResult` is
    its attribute ``result``).

    ``mode``: "forward" (:func:`auvsim.tune.sensitivity.run`: the sensitivities of every cost, in groups of
    directions that ``threads`` can share) or "adjoint" (:func:`auvsim.tune.sensitivity.adjoint`: the
    gradient of this objective only, at a cost that does not grow with the number of parameters;
    the result then has no ``dcosts``).

    Parameters
    ----------
    objective : Objective
        The objective (:func:`parse`); its settings are checked against the scenario first.
    sc : Scenario
        The scenario to run (a :class:`~auvsim.scenario.Scenario`, not a name).
    params : sequence of str
        Names of the parameter layout of the scenario's family (``sc.layouts.param``) to differentiate with
        respect to; the gradient has one entry per name, in this order.
    p : array_like, optional
        The parameter vector to run with, in the order of ``sc.layouts.param`` (default: the scenario's own,
        ``sc.param_vector()``).
    threads : int
        Threads over the groups of directions (forward mode only; the adjoint runs on one).
    backend : {"compiled", "casadi"}
        The kernels of the forward mode; the adjoint runs on "compiled" only.
    pool : concurrent.futures.Executor, optional
        Where the forward mode's groups run (default: a pool of ``threads`` made for this call); not used by
        the adjoint.
    mode : {"forward", "adjoint"}
        How the gradient is computed (:data:`GRADIENT_MODES`).

    Returns
    -------
    Value
        As :func:`evaluate` gives it, and ``result``, the run's
        :class:`~auvsim.tune.sensitivity.SensitivityResult`.

    Raises
    ------
    ArgumentError
        An unknown ``mode``, objective settings out of range, corner terms for a scenario with no corner inside
        its horizon, or ``mode="adjoint"`` with another backend than "compiled".
    """
    from . import sensitivity  # noqa: PLC0415

    if mode not in GRADIENT_MODES:
        raise ArgumentError(f"gradient mode {mode!r}; allowed: {', '.join(GRADIENT_MODES)}")
    cp, snaps = cost_parameters(objective, sc), snapshot_steps(objective, sc)
    if mode == "adjoint":
        result, value, gradient = sensitivity.adjoint(sc, params, cp, lambda r: cost_weights(objective, sc, r),
                                                      p=p, snapshot_steps=snaps, backend=backend)
        value.gradient = gradient
    else:
        result = sensitivity.run(sc, params, cp, p=p, snapshot_steps=snaps, threads=threads, backend=backend,
                                 pool=pool)
        value = evaluate(objective, sc, result)
    value.result = result
    return value


#: How :func:`value_and_gradient` differentiates.
GRADIENT_MODES = ("forward", "adjoint")


def cost_weights(objective, sc, result):
    """The objective of a forward pass and its derivative with respect to every cumulative cost at every
    snapshot: ``(Value, weights)`` with ``weights`` of shape ``result.costs.shape`` (the seeds of the
    adjoint sweep).

    :func:`evaluate` combines the cost sensitivities linearly, with coefficients from the costs
    alone; evaluated on unit sensitivities (one "parameter" per snapshot and cost) its gradient is
    therefore those coefficients.
    """
    n_snap, nc = result.costs.shape
    unit = dataclasses.replace(result, params=tuple(range(n_snap * nc)),
                               dcosts=np.eye(n_snap * nc).reshape(n_snap, nc, n_snap * nc))
    value = evaluate(objective, sc, unit)
    return value, value.gradient.reshape(n_snap, nc)

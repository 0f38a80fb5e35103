"""SymPy twin of the paper's law or a baseline on the REMUS 100 (``derivation.closed_loop.remus100_closed_loop``).

Assembled from the two independent SymPy derivations, never from the CasADi builder:

* the law, its regulator, estimator and command filters on the 5-DOF state
  ``x, y, z, theta, psi, u, v, w, q, r`` (:func:`.closed_loop.recorded_quantities`
  of the design, or a baseline's :func:`.baseline.recorded_quantities`,
  docs/baselines.md: the controller's model is the ``m11 ..`` symbols);
* the six-DOF plant of :mod:`.remus100` (``M nu' = b`` and the kinematics), its
  parameters renamed ``plant_<name>``, its current the exogenous ``current_n ..``;
* the inputs (docs/remus100.md §5, docs/remus100_study.md §1): the demand of
  :func:`.closed_loop.demanded_inputs` within the limits of Assumption 1
  (:func:`.closed_loop.applied_inputs`), then either ideal forces ``(X, M, N)``
  or the allocation of :func:`.remus100.allocation` (solved there with
  ``sympy.solve``) at the relative velocity, limited to ``+-n_max``,
  ``+-delta_max``, driving the actuator states ``a' = Min(Max((c - a) / T,
  -rate), rate)``, whose forces :func:`.remus100.actuator_forces` are applied;
  the disturbance ``omega`` as the forces ``(X, Y, Z, M, N)``;
* PythonVehicleSimulator's autopilots (``pvs_autopilots``, docs/baselines.md §2.5, fins only) command
  the fins directly: the allocation is their ``(n, delta_s, delta_r)`` (:func:`pvs_allocation`),
  limited and driving the same actuators; their ``tau`` is the ``(X, M, N)`` that the limited commands
  produce at the relative velocity, and the zero-order hold of the demand does not apply.

The mass matrix is solved numerically at each point (NumPy), as in
tests/test_remus100.py; every other quantity is a SymPy expression, evaluated by
:func:`evaluate`.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sympy as sp

from ..layout import REMUS100_ACTUATOR_PARAMS, REMUS100_ACTUATOR_STATES, REMUS100_PARAMS
from . import remus100 as SR
from .baseline import PVS, BaselineDesign, recorded_quantities_of
from .baseline import controller_rhs as baseline_controller_rhs  # the name controller_rhs is a key here
from .closed_loop import applied_inputs, demanded_inputs, limited, recorded_lyapunov
from .controller import Design, as_design
from .numeric import ARG_NAMES as PAPER_ARG_NAMES
from .symbols import symbols

__all__ = ["Remus100Design", "INPUTS", "ARG_NAMES", "quantities", "evaluate", "propeller_speed", "pvs_allocation"]

#: How the law's demand reaches the plant.
INPUTS = ("forces", "fins")
#: The REMUS 100 closed loop's symbols that the paper's derivation does not have.
EXTRA_NAMES = ("phi", "p") + tuple(f"plant_{n}" for n in REMUS100_PARAMS) + REMUS100_ACTUATOR_STATES \
    + REMUS100_ACTUATOR_PARAMS + ("meas_phi", "meas_p")
#: Whether the propeller, stern planes and rudder are asked beyond their magnitude (1) or not (0): the
#: flags a baseline's anti-windup reads on the fins (docs/baselines.md §2.4). Own symbols, computed by
#: :func:`saturation_flags` from the allocation, so that the rates are not Piecewise in Abs(allocation).
SATURATION_FLAGS = ("saturated_n", "saturated_delta_s", "saturated_delta_r")
EXTRA_NAMES += SATURATION_FLAGS
#: Argument order of :func:`evaluate`'s compiled functions.
ARG_NAMES = tuple(PAPER_ARG_NAMES) + tuple(n for n in EXTRA_NAMES if n not in PAPER_ARG_NAMES)
_SYMS = {**symbols().all, **{n: sp.Symbol(n, real=True) for n in EXTRA_NAMES}}
_ARGS = tuple(_SYMS[n] for n in ARG_NAMES)
#: State symbols of the plant part, in ``derivation.layout.REMUS100_PLANT_STATES`` order.
PLANT_STATES = SR.STATE_NAMES


@dataclass(frozen=True)
class Remus100Design:
    """The paper's law (a :class:`.controller.Design`) or a baseline (a :class:`.baseline.BaselineDesign`,
    docs/baselines.md) on the REMUS 100 with ``inputs`` "forces" or "fins".

    The law is that of the paper's loop with sensors (``environment="ocean"``): it reads the held measurement
    where the hold's ``measuring`` flag is on (docs/navigation.md §5.7); the REMUS's own current, its fins and
    propeller are this design's, not that loop's."""

    law: Design = Design(environment="ocean")
    inputs: str = "forces"

    def __post_init__(self):
        if self.inputs not in INPUTS:
            raise ValueError(f"inputs={self.inputs!r}; allowed: {INPUTS}")
        if _law(self.law).environment != "ocean":
            # the paper's "ocean" loop: the law reads the held measurement where the sensors are on
            raise ValueError("the REMUS 100's law is that of the loop with sensors: environment='ocean'")
        if _is_pvs(self.law) and self.inputs != "fins":
            raise ValueError(f"the baseline {PVS!r} commands the REMUS 100's fins (docs/baselines.md §2.5): "
                             f"inputs='fins', not {self.inputs!r}")


def _is_pvs(law):
    return isinstance(law, BaselineDesign) and law.family == PVS


def _law(law):
    """The law of a design: a :class:`.baseline.BaselineDesign` as it is, else :func:`.controller.as_design`."""
    return law if isinstance(law, BaselineDesign) else as_design(law)


def _renaming():
    """REMUS 100 parameter and current symbols -> the closed loop's (``plant_<name>``, ``current_n`` ..)."""
    s = symbols()
    out = {SR.P[n]: _SYMS[f"plant_{n}"] for n in REMUS100_PARAMS}
    out.update(zip(SR.S.current, s.current))
    out.update(zip(SR.S.current_rate, s.current_rate))
    out.update(zip(SR.S.current_acceleration, s.current_acceleration))
    return out


def propeller_speed(thrust, nu_r):
    """The shaft speed [rpm] whose thrust is ``thrust`` at the relative velocity ``nu_r`` (docs/remus100.md
    §5.2 step 3), in :mod:`.remus100`'s parameter symbols.

    ``a n^2 + b n = T`` with ``a = rho D^4 KT_0``, ``b = rho D^3 (KT_max - KT_0) V_a / J_max``,
    ``V_a = wake_factor U_r`` (n in rev/s): the larger root ``(-b + sqrt(b^2 + 4 a T)) / (2 a)`` where it
    is real, else the reversing branch ``-sqrt(-T / a)``. Written here in closed form (the fins
    variants' :func:`.remus100.allocation` solves the same equation with ``sympy.solve``; tested equal).
    """
    P = SR.P
    D, rho = P["D_prop"], P["rho"]
    U = sp.sqrt(nu_r[0] ** 2 + nu_r[1] ** 2 + nu_r[2] ** 2)
    a = rho * D ** 4 * P["KT_0"]
    b = rho * D ** 3 * (P["KT_max"] - P["KT_0"]) * P["wake_factor"] * U / P["J_max"]
    disc = b ** 2 + 4 * a * thrust
    n_rps = sp.Piecewise(((-b + sp.sqrt(disc)) / (2 * a), disc >= 0), (-sp.sqrt(-thrust / a), True))
    return 60 * n_rps


def pvs_allocation(tau_u, delta_s, delta_r, rpm, nu_r):
    """What ``pvs_autopilots`` asks of the actuators (docs/baselines.md §2.5), in :mod:`.remus100`'s symbols.

    The fin angles as commanded; the shaft speed ``rpm`` where ``rpm > 0`` (PVS's constant command), else
    :func:`propeller_speed` of ``T = (tau_u - X_fins) / (1 - t_prop)``, ``X_fins = -k_r delta_r^2 -
    k_s delta_s^2`` the fins' drag at the commanded (unlimited) angles, the fin gains at the relative
    velocity ``nu_r`` (as :func:`.remus100.actuator_forces`, no speed floor).

    Returns
    -------
    sympy.Matrix
        ``(n [rpm], delta_s, delta_r)``, unlimited.
    """
    u, v, w = nu_r[0], nu_r[1], nu_r[2]
    X_r, X_s, _, _ = SR._fins(delta_r, delta_s, u ** 2 + v ** 2, u ** 2 + w ** 2)
    thrust = (tau_u - X_r - X_s) / (1 - SR.P["t_prop"])
    n = sp.Piecewise((rpm, rpm > 0), (propeller_speed(thrust, nu_r), True))
    return sp.Matrix([n, delta_s, delta_r])


def _commanded_forces(n, delta_s, delta_r, nu_r):
    """``(X, M, N)`` that the commands ``(n [rpm], delta_s, delta_r)`` produce at the relative velocity
    ``nu_r`` (docs/remus100.md §5.1), in the closed loop's symbols (``plant_<name>``): ``X = (1 - t_prop)
    T(n) + X_r + X_s``, ``M = x_stern k_s delta_s``, ``N = -x_rudder k_r delta_r``, ``T(n) = rho D^4
    (KT_0 |n| n + (KT_max - KT_0) / J_max (V_a / D) max(n, 0))`` (n in rev/s), ``V_a = wake_factor U_r``.

    The same maps as :func:`.remus100.actuator_forces` (tested equal), written without its ``Piecewise``
    on ``n > 0`` and with ``Abs`` and ``Max`` left unevaluated: the commands here are the limited
    ``Min(Max(..))`` of the law's expressions, which SymPy would otherwise try to simplify for minutes.
    """
    P = {k: _SYMS[f"plant_{k}"] for k in REMUS100_PARAMS}
    u, v, w = nu_r[0], nu_r[1], nu_r[2]
    n_p = n / 60
    D, rho = P["D_prop"], P["rho"]
    V_a = P["wake_factor"] * sp.sqrt(u ** 2 + v ** 2 + w ** 2)
    thrust = rho * D ** 4 * (P["KT_0"] * sp.Abs(n_p, evaluate=False) * n_p
                             + (P["KT_max"] - P["KT_0"]) / P["J_max"] * (V_a / D) * sp.Max(n_p, 0, evaluate=False))
    k_r = sp.Rational(1, 2) * rho * (u ** 2 + v ** 2) * P["A_rudder"] * P["CL_rudder"]
    k_s = sp.Rational(1, 2) * rho * (u ** 2 + w ** 2) * P["A_stern"] * P["CL_stern"]
    return sp.Matrix([(1 - P["t_prop"]) * thrust - k_r * delta_r ** 2 - k_s * delta_s ** 2,
                      P["x_stern"] * k_s * delta_s, -P["x_rudder"] * k_r * delta_r])


@lru_cache(maxsize=None)
def quantities(design):
    """Every recorded quantity and the right-hand side of the REMUS 100 closed loop.

    Returns
    -------
    dict
        The controller's quantities of :func:`.closed_loop.recorded_quantities`
        (errors, virtual controls, their rates, G, det, tau, V5 with the plant's
        masses ``M_11, M_55, M_66``, NaN for a baseline), and ``tau_demand``, ``tau_applied``
        (X, M, N of the forces applied), ``allocation``, ``actuator_command``,
        ``produced`` (6), ``U_r``, ``current_body``, ``relative_velocity``,
        ``M`` (6x6) and ``b`` (6) with ``M nu' = b``, ``kinematics`` (6),
        ``controller_rhs`` (state symbol -> rate: regulator, estimates,
        filters, baseline states), ``actuator_rhs`` (3). Expressions containing ``tau_u ..``
        are evaluated at the solved law. ``pvs_autopilots`` (docs/baselines.md §2.5): ``allocation``
        is :func:`pvs_allocation` of the family's commands, ``tau`` and ``tau_demand`` the ``(X, M, N)``
        of the limited commands at the relative velocity (no hold); nothing is in the symbols ``tau``.
    """
    s = symbols()
    law = _law(design.law)
    q = dict(recorded_quantities_of(law))
    rename = _renaming()
    nu_r = SR.relative_velocity()  # in SR's current symbols: renamed below
    bounds = [_SYMS[n] for n in ("n_max", "delta_s_max", "delta_r_max")]
    if _is_pvs(law):
        # the family's own commands (docs/baselines.md §2.5): no demand of forces, no hold
        commands = q["commands"]
        clash = set().union(*(sp.sympify(c).free_symbols for c in commands)) & set(rename)
        assert not clash, f"the law's symbols clash with the REMUS 100's parameters: {sorted(map(str, clash))}"
        alloc = list(pvs_allocation(*commands, s.pvs_rpm, nu_r))
    else:
        lim = applied_inputs(environment="still")  # the demand within +-tau_max
        # the allocation at the relative velocity, of the limited demand
        alloc = [e.xreplace({SR.S.u: nu_r[0], SR.S.v: nu_r[1], SR.S.w: nu_r[2],
                             SR.S.tau_u: lim[0], SR.S.tau_q: lim[1], SR.S.tau_r: lim[2]})
                 for e in SR.allocation()]
    command = [limited(a, b) for a, b in zip(alloc, bounds)]
    act = [_SYMS[n] for n in REMUS100_ACTUATOR_STATES]
    if design.inputs == "fins":
        produced = SR.actuator_forces(n=act[0], delta_r=act[2], delta_s=act[1], nu_r=nu_r)
        T = [_SYMS[n] for n in ("T_n", "T_delta_s", "T_delta_r")]
        rate = [_SYMS[n] for n in ("n_rate_max", "delta_s_rate_max", "delta_r_rate_max")]
        act_rhs = [limited((c - a) / t, r) for c, a, t, r in zip(command, act, T, rate)]
    else:
        produced = sp.Matrix([lim[0], 0, 0, 0, lim[1], lim[2]])
        act_rhs = [sp.Integer(0)] * 3
    loads = sp.Matrix([s.omega_u, s.omega_v, s.omega_w, 0, s.omega_q, s.omega_r])
    M, b, kin = SR.dynamics()
    forces = produced + loads
    b = b.xreplace(dict(zip(SR.S.tau, forces)))
    nu_c, _ = SR.current()

    def plant(e):
        # unevaluated: xreplace rebuilds every node it renames in, and a rebuilt Min or Max would search again
        with sp.evaluate(False):
            return e.xreplace(rename)

    M = plant(M)
    masses = {s.plant_m11: M[0, 0], s.plant_m55: M[4, 4], s.plant_m66: M[5, 5]}
    out = {k: q[k] for k in q if k not in ("rhs", "tau_applied", "current_body", "relative_velocity", "measured")}
    # a baseline has no Lyapunov function of the paper's errors (docs/baselines.md §4)
    out["V5"] = sp.nan if isinstance(law, BaselineDesign) else recorded_lyapunov(law).xreplace(masses)
    out["tau_demand"] = sp.Matrix(demanded_inputs())
    if _is_pvs(law):
        # the forces the limited commands produce at the relative velocity: the family's command and
        # its demand (no hold: sampled control is refused for this family)
        out["tau"] = _commanded_forces(*(plant(c) for c in command), plant(nu_r))
        out["tau_demand"] = out["tau"]
    out["tau_applied"] = plant(sp.Matrix([produced[0], produced[4], produced[5]]))
    out["allocation"] = plant(sp.Matrix(alloc))
    out["actuator_command"] = plant(sp.Matrix(command))
    out["produced"] = plant(produced)
    out["U_r"] = plant(sp.sqrt(nu_r[0] ** 2 + nu_r[1] ** 2 + nu_r[2] ** 2))
    out["current_body"] = plant(nu_c)
    out["relative_velocity"] = plant(nu_r[0:3, 0])
    # what the law sees: the held measurement where the sensors are on (roll and its rate too, unread by it)
    out["measured"] = sp.Matrix([sp.Piecewise((_SYMS[f"meas_{n}"], s.measuring > sp.Rational(1, 2)), (_SYMS[n], True))
                                 for n in PLANT_STATES])
    out["M"], out["b"], out["kinematics"] = M, plant(b), kin
    out["controller_rhs"] = {k: v for k, v in q["rhs"].items() if k in s.S + s.what + s.filter + s.baseline}
    if isinstance(law, BaselineDesign) and not _is_pvs(law) and design.inputs == "fins":
        # the anti-windup also stops where the axis's actuator saturates (docs/baselines.md §2.4)
        flags = {_SYMS[name]: _SYMS[flag] for name, flag in zip(("int_u", "int_theta", "int_psi"), SATURATION_FLAGS)}
        out["controller_rhs"].update(baseline_controller_rhs(law, saturated=flags))
    out["actuator_rhs"] = plant(sp.Matrix(act_rhs))
    if _is_pvs(law):
        leaked = {k for k, v in out.items() if isinstance(v, (sp.Basic, sp.MatrixBase))
                  and sp.sympify(v).free_symbols & set(s.tau)}
        leaked |= {"controller_rhs"} if any(sp.sympify(v).free_symbols & set(s.tau)
                                            for v in out["controller_rhs"].values()) else set()
        assert not leaked, f"{PVS}: quantities in the symbols tau: {sorted(leaked)}"
    return out


def saturation_flags(design, point):
    """``point`` with the :data:`SATURATION_FLAGS` of its allocation (1 where |allocation| > the actuator's
    magnitude), from this twin's own allocation."""
    alloc = evaluate(design, ("allocation",), point)["allocation"]
    limits = [np.asarray(point[n], dtype=float) for n in ("n_max", "delta_s_max", "delta_r_max")]
    flags = {f: (np.abs(a) > m).astype(float) for f, a, m in zip(SATURATION_FLAGS, alloc, limits)}
    return dict(point, **flags)


@lru_cache(maxsize=None)
def _compiled(design, names):
    """One lambdified function of the named quantities (each flattened), and their sizes."""
    q = quantities(design)
    exprs, sizes = [], []
    for name in names:
        value = q[name]
        if isinstance(value, dict):
            value = list(value.values())
        flat = list(value) if isinstance(value, (sp.MatrixBase, list, tuple)) else [value]
        exprs += flat
        sizes.append(len(flat))
    return sp.lambdify(_ARGS, exprs, modules="numpy", cse=True), tuple(sizes)


def evaluate(design, names, point):
    """The quantities ``names`` of :func:`quantities` at ``point`` (name -> array (n,)), each an array
    ``(size, n)``; ``"nu_dot"`` is ``M^-1 b`` solved pointwise."""
    wanted = tuple(n for n in names if n != "nu_dot") + (("M", "b") if "nu_dot" in names else ())
    fn, sizes = _compiled(design, wanted)
    n = max(np.size(v) for v in point.values())
    args = [np.broadcast_to(np.asarray(point.get(a, 0.0), dtype=float), (n,)) for a in ARG_NAMES]
    with np.errstate(all="ignore"):
        flat = [np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in fn(*args)]
    out, start = {}, 0
    for name, size in zip(wanted, sizes):
        out[name] = np.array(flat[start:start + size])
        start += size
    if "nu_dot" in names:
        M = np.moveaxis(out["M"].reshape(6, 6, n), -1, 0)
        b = np.moveaxis(out["b"], -1, 0)[..., None]
        out["nu_dot"] = np.moveaxis(np.linalg.solve(M, b)[..., 0], 0, -1)
    return out


def compile_exprs(exprs):
    """A NumPy function ``f(point) -> array (len(exprs), n)`` of SymPy expressions over :data:`ARG_NAMES`."""
    fn = sp.lambdify(_ARGS, list(exprs), modules="numpy", cse=True)

    def call(point):
        n = max(np.size(v) for v in point.values())
        args = [np.broadcast_to(np.asarray(point.get(a, 0.0), dtype=float), (n,)) for a in ARG_NAMES]
        with np.errstate(all="ignore"):
            return np.array([np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in fn(*args)])
    return call

"""Numerical evaluation helpers for the identity checks.

Large expressions are compared at random points rather than by
``simplify``: :func:`compile_expr` lambdifies with common-subexpression
elimination over a fixed argument list (every project symbol), and
:func:`random_points` draws a seeded sample of states, reference jets,
parameters, gains and inputs in ranges where all expressions are defined
(``v_t > 0``, ``|theta| < pi/2``), including the run-time parameters of the
closed loop as simulated (plant parameters, option parameters, input
limits, hold).
"""
from functools import lru_cache

import numpy as np
import sympy as sp

from .symbols import (
    CURRENT_ACCELERATION_NAMES,
    CURRENT_NAMES,
    CURRENT_RATE_NAMES,
    NOISE_NAMES,
    STATE_NAMES,
    VEHICLE_NAMES,
    paper_values,
    symbols,
)

__all__ = ["ARG_NAMES", "compile_expr", "evaluate", "random_points",
           "max_rel_error", "solve_tau", "on_track_point"]

_S = symbols()
#: Argument order of every compiled function (all project symbols).
ARG_NAMES = tuple(_S.all)
_ARGS = tuple(_S.all[n] for n in ARG_NAMES)


def compile_expr(expr):
    """Lambdify ``expr`` (scalar or Matrix) over :data:`ARG_NAMES` (NumPy).

    Compiled functions are cached by expression.

    Returns
    -------
    callable
        ``f(point)`` where ``point`` maps names to floats or equal-length
        arrays; returns an array (broadcast to the sample size) or, for a
        Matrix, an array of shape ``(rows, cols, n)``.
    """
    if isinstance(expr, sp.MatrixBase):
        expr = sp.ImmutableMatrix(expr)
    else:
        expr = sp.sympify(expr)
    return _compile(expr)


@lru_cache(maxsize=None)
def _compile(expr):
    if isinstance(expr, sp.MatrixBase):
        shape = expr.shape
        flat = list(expr)
        fn = sp.lambdify(_ARGS, flat, modules="numpy", cse=True)

        def run_m(point):
            vals = _call(fn, point)
            n = _size(point)
            arr = np.array([np.broadcast_to(np.asarray(v, dtype=float), (n,))
                            for v in vals])
            return arr.reshape(shape + (n,))
        return run_m
    fn = sp.lambdify(_ARGS, sp.sympify(expr), modules="numpy", cse=True)

    def run(point):
        return np.broadcast_to(np.asarray(_call(fn, point), dtype=float),
                               (_size(point),)).copy()
    return run


def _size(point):
    return max(np.size(v) for v in point.values())


def _call(fn, point):
    n = _size(point)
    args = [np.broadcast_to(np.asarray(point.get(name, 0.0), dtype=float),
                            (n,)) for name in ARG_NAMES]
    with np.errstate(all="ignore"):
        return fn(*args)


def evaluate(expr, point):
    """Compile and evaluate ``expr`` at ``point`` (see :func:`compile_expr`)."""
    return compile_expr(expr)(point)


def random_points(n=200, seed=0, paper=False, angle_error_max=None,
                  pitch_max=None, **fixed):
    """Seeded random sample of every symbol.

    Parameters
    ----------
    n : int
        Number of points.
    seed : int
        Seed of ``numpy.random.default_rng``.
    paper : bool
        If true, parameters, gains and disturbances take the numbers of
        :func:`paper_values` instead of random values.
    angle_error_max : float, optional
        If given, draw ``e_psi`` and ``e_theta`` uniformly in
        ``(-angle_error_max, angle_error_max)`` (``theta`` then clipped to
        ``+-1.3`` or ``+-pitch_max``) instead of drawing ``psi``, ``theta``
        freely (keeps Eq. 47 well conditioned).
    pitch_max : float, optional
        Draw ``theta`` in ``(-pitch_max, pitch_max)`` (default 1.2 rad,
        68.8 deg); must be below pi/2.
    **fixed
        Name -> value (scalar or array) overriding the draw.

    Returns
    -------
    dict
        Name -> ``ndarray`` of shape ``(n,)``. Velocities, rates, estimates,
        regulator and filter states of both signs; ``v_t`` in (0.4, 2);
        ``B_j`` and ``D_j`` drawn independently (so ``B != D``); the plant's
        parameters ``plant_*`` within 30 % of the model's; projection
        bounds ``what_max_i``, the limit ``virtual_velocity_max`` and the
        input limits ``tau_max_i`` infinite at about a quarter of the
        points and finite (often active) elsewhere; the hold on at about a
        quarter of the points. The draws of the paper's symbols come first,
        so adding symbols at the end keeps them; the states and gains of
        ``pvs_autopilots`` come from a stream of their own (:func:`_pvs_draws`).

    Notes
    -----
    This function is long because its draws come from one generator in a fixed order, which every
    stored check depends on: each block draws one group of symbols, and moving a block elsewhere
    would change every draw after it.
    """
    rng = np.random.default_rng(seed)
    U = lambda a, b: rng.uniform(a, b, n)  # noqa: E731
    p = {}
    for c in "xyz":
        p[c] = U(-5, 5)
        p[f"{c}_d"] = U(-5, 5)
    p["theta"] = U(-1.2, 1.2) if pitch_max is None else U(-pitch_max, pitch_max)
    p["psi"] = U(-np.pi, np.pi)
    p["u"] = U(-2, 2)
    for c in ("v", "w", "q", "r"):
        p[c] = U(-1, 1)
    for c in "uqr":
        p[f"S_{c}"] = U(-5, 5)
        p[f"what_{c}"] = U(-2, 2)
    ang = U(-np.pi, np.pi)
    sp_t = U(0.4, 2.0)
    p["x_d1"], p["y_d1"] = sp_t * np.cos(ang), sp_t * np.sin(ang)
    p["z_d1"] = U(-1, 1)
    for k in (2, 3):
        for c in "xyz":
            p[f"{c}_d{k}"] = U(-1, 1)
    for c in ("u", "v", "w", "q", "r"):
        p[f"omega_{c}"] = U(-2, 2)
    for name in ("m11", "m22", "m33", "m55", "m66"):
        p[name] = U(50, 300)
    for name in ("X_u", "X_uu", "Y_v", "Y_vv", "Z_w", "Z_ww", "M_q", "M_qq",
                 "N_r", "N_rr"):
        p[name] = U(10, 200)
    p["W_GM"] = U(10, 50)
    for name in ("k1", "k2", "k3", "k4", "k5"):
        p[name] = U(0.2, 3)
    for c in "uqr":
        p[f"c_{c}"] = U(0.1, 1)
        p[f"A_{c}"] = U(1, 20)
        p[f"B_{c}"] = U(1, 15)
        p[f"D_{c}"] = U(1, 15)
        p[f"sigma_{c}"] = U(0, 1)
    for c in "uqr":
        p[f"tau_{c}"] = U(-100, 100)
    if angle_error_max is not None:
        a = angle_error_max
        psi_d = np.arctan2(p["y_d1"], p["x_d1"])
        theta_d = -np.arctan(p["z_d1"] / np.hypot(p["x_d1"], p["y_d1"]))
        p["psi"] = psi_d + U(-a, a)
        clip = 1.3 if pitch_max is None else pitch_max
        p["theta"] = np.clip(theta_d + U(-a, a), -clip, clip)
    # the closed loop as simulated (docs/law.md §4-5, §8-9)
    for c in "qr":
        p[f"xf_{c}"] = U(-2, 2)
        p[f"xf_{c}_dot"] = U(-5, 5)
    for name in VEHICLE_NAMES:
        if name != "m":  # drawn below, with the ocean loop's symbols
            p[f"plant_{name}"] = p[name] * U(0.7, 1.3)

    def sometimes_inf(a, b, share=0.25):
        return np.where(U(0, 1) < share, np.inf, U(a, b))

    p["filter_omega"] = U(1, 50)
    p["filter_zeta"] = U(0.3, 2)
    for c in "uqr":
        p[f"what_max_{c}"] = sometimes_inf(0.1, 2)
    p["virtual_velocity_max"] = sometimes_inf(0.2, 1.5)
    for c in "uqr":
        p[f"tau_max_{c}"] = sometimes_inf(5, 300)
    p["hold"] = (U(0, 1) < 0.25).astype(float)
    for c in "uqr":
        p[f"tau_hold_{c}"] = U(-100, 100)
    # the ocean loop (docs/environment.md): current, actuators, the measured state
    p["m"] = U(50, 300)
    p["plant_m"] = p["m"] * U(0.7, 1.3)
    for name in CURRENT_NAMES:
        p[name] = U(-1, 1)
    for name in CURRENT_RATE_NAMES:
        p[name] = U(-0.2, 0.2)
    for name in CURRENT_ACCELERATION_NAMES:  # unrelated to the rate: a sheared current has one, not the other
        p[name] = U(-0.2, 0.2)
    for name in NOISE_NAMES:
        p[name] = U(-0.1, 0.1)
    p["actuator_on"] = (U(0, 1) < 0.5).astype(float)
    for c in "uqr":
        p[f"actuator_T_{c}"] = U(0.05, 1.0)
        p[f"actuator_rate_{c}"] = sometimes_inf(10, 500)
        p[f"tau_act_{c}"] = U(-100, 100)
    p["measuring"] = (U(0, 1) < 0.5).astype(float)
    for name in STATE_NAMES[:10]:
        p[f"meas_{name}"] = p[name] + U(-0.2, 0.2)
    # the baselines (docs/baselines.md): their states and gains
    for name, (a, b) in (("int_u", (-2, 2)), ("int_theta", (-1, 1)), ("int_psi", (-1, 1)), ("ilos_y", (-5, 5)),
                         ("ilos_z", (-5, 5)), ("crab_h", (-0.4, 0.4)), ("crab_v", (-0.4, 0.4)),
                         ("psi_ref", (-np.pi, np.pi)), ("psi_ref_rate", (-0.5, 0.5)), ("psi_ref_acc", (-0.5, 0.5)),
                         ("theta_ref", (-1, 1)), ("theta_ref_rate", (-0.5, 0.5)), ("theta_ref_acc", (-0.5, 0.5))):
        p[name] = U(a, b)
    for name, (a, b) in (("los_delta", (2, 30)), ("ilos_kappa", (0.1, 2)), ("alos_gamma", (1e-4, 0.05))):
        for plane in "hv":
            p[f"{name}_{plane}"] = U(a, b)
    p["speed_k"], p["speed_delta"] = U(0.05, 1), U(1, 20)
    for name in ("pid_kp_u", "pid_ki_u", "pid_kp_theta", "pid_kd_theta", "pid_ki_theta", "pid_kp_psi", "pid_kd_psi",
                 "pid_ki_psi"):
        p[name] = U(0.01, 3)
    for axis in ("theta", "psi"):
        p[f"smc_lambda_{axis}"], p[f"smc_kd_{axis}"] = U(0.05, 2), U(0, 2)
        p[f"smc_k_{axis}"], p[f"smc_phi_{axis}"] = U(0, 0.5), U(0.02, 1)
        p[f"ref_omega_{axis}"], p[f"ref_zeta_{axis}"] = U(0.05, 2), U(0.5, 1.5)
    p.update(_pvs_draws(n, seed))
    if paper:
        for k, v in paper_values().items():
            p[k] = np.full(n, v)
            if k in VEHICLE_NAMES:
                p[f"plant_{k}"] = np.full(n, v)
    for k, v in fixed.items():
        p[k] = np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()
    return p


#: PythonVehicleSimulator's REMUS 100 autopilot defaults (docs/baselines.md §2.5, table); the sample draws each
#: gain within a factor 0.5-2 of it.
PVS_DEFAULTS = dict(pvs_omega_z=0.02, pvs_kp_z=0.1, pvs_t_z=100.0, pvs_kp_theta=5.0, pvs_kd_theta=2.0,
                    pvs_ki_theta=0.3, pvs_k_w=5.0, pvs_nomoto_t=1.0, pvs_nomoto_k=0.25, pvs_lambda=0.1, pvs_kd=0.5,
                    pvs_k_sigma=0.05, pvs_phi=0.1, pvs_ref_omega=0.1, pvs_ref_zeta=1.0, pvs_r_max=np.radians(5.0))


def _pvs_draws(n, seed):
    """The states and gains of ``pvs_autopilots`` (docs/baselines.md §2.5), from their own stream.

    A separate generator (spawned from ``seed``) so that the draws of every other symbol stay as they
    were before the family existed. With ``psi_ref_rate`` in (-0.5, 0.5) (drawn with the other baselines)
    and ``pvs_r_max`` in (0.044, 0.17) rad/s, the rate limit of the heading's reference model is active
    at about 40 % of the points and inactive at the others; ``pvs_rpm`` is 0 (the speed law drives the
    propeller) at about half of the points and 500-1600 rpm at the others.
    """
    rng = np.random.default_rng(np.random.SeedSequence(entropy=seed, spawn_key=(2500,)))
    U = lambda a, b: rng.uniform(a, b, n)  # noqa: E731
    p = {"depth_cmd_filtered": U(-5, 60), "int_depth": U(-200, 200)}
    for name, default in PVS_DEFAULTS.items():
        p[name] = default * np.exp(U(np.log(0.5), np.log(2.0)))
    p["pvs_rpm"] = np.where(U(0, 1) < 0.5, 0.0, U(500, 1600))
    return p


def max_rel_error(a, b):
    """``max |a - b| / max(1, |a|, |b|)`` over the sample (NaN counts as inf)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    err = np.abs(a - b) / np.maximum(1.0, np.maximum(np.abs(a), np.abs(b)))
    err = np.where(np.isfinite(err), err, np.inf)
    return float(np.max(err))


def solve_tau(G_fn, F_fn, point):
    """Solve ``(I - G) tau = F`` pointwise (the implicit law, docs/law.md §5).

    Returns
    -------
    dict
        ``point`` updated with ``tau_u, tau_q, tau_r``.
    """
    G = np.moveaxis(G_fn(point), -1, 0)
    F = np.moveaxis(F_fn(point), -1, 0)
    tau = np.linalg.solve(np.eye(3)[None] - G, F)
    out = dict(point)
    for i, name in enumerate(("tau_u", "tau_q", "tau_r")):
        out[name] = tau[:, i, 0]
    return out


def on_track_point(speed=1.0, heading=0.0, e_psi=0.0, u=None, n=1, **extra):
    """State exactly on a straight level track (docs/model.md §4-5 numbers).

    Parameters
    ----------
    speed : float
        Reference speed ``v_t = v_p`` (m/s) of the straight level leg.
    heading : float
        Direction of the leg (``psi_d``).
    e_psi : float
        Yaw error: the vehicle heads ``psi = psi_d + e_psi`` (``+-pi/2``
        just after a right-angle corner).
    u : float or array, optional
        Surge speed; default ``speed`` (the on-track value of ``u_d`` when
        ``e_psi = 0``).
    n : int
        Sample size (broadcast).
    **extra
        Overrides.

    Returns
    -------
    dict
        Zero position, pitch and estimation errors, ``v = w = q = r = 0``,
        ``S = 0``, ``what = omega``; paper parameters (docs/model.md §4-5,
        docs/law.md §2, §8).
    """
    p = {k: np.full(n, v) for k, v in paper_values().items()}
    zero = ("x", "y", "z", "x_d", "y_d", "z_d", "theta", "v", "w", "q", "r",
            "S_u", "S_q", "S_r", "z_d1", "x_d2", "y_d2", "z_d2", "x_d3",
            "y_d3", "z_d3", "tau_u", "tau_q", "tau_r")
    for k in zero:
        p[k] = np.zeros(n)
    p["x_d1"] = np.full(n, speed * np.cos(heading))
    p["y_d1"] = np.full(n, speed * np.sin(heading))
    p["psi"] = np.full(n, heading + e_psi)
    p["u"] = np.broadcast_to(np.asarray(speed if u is None else u,
                                        dtype=float), (n,)).copy()
    for c in "uqr":
        p[f"what_{c}"] = p[f"omega_{c}"].copy()
    for k, v in extra.items():
        p[k] = np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()
    return p

"""Closed loop and the error dynamics, Eq. (35); the closed loop as simulated.

The closed loop is the plant (Eq. 3-4, true disturbances) driven by the
implicit law of :mod:`.controller`, with the regulator Eq. (28) and the
estimator of docs/law.md §4. Time derivatives along it are taken with the
input symbols ``tau_u, tau_q, tau_r`` kept free; they equal the closed-loop
derivatives when evaluated at the solved ``tau = (I - G)^{-1} F``.

The derived error dynamics (what Eq. 35 should read) differ from the printed
ones in four places: the disturbance estimation errors carry ``1/m_ii``;
the e_beta row has ``+e_z`` (printed ``-e_z``); the cross terms of the
e_q, e_r rows are paired as in Eq. (27) (printed: swapped, as in Eq. 29);
and the e_u row has ``-e_x`` (printed ``-x_e``, the earth-frame error).

There is one more, structural, difference (not in the paper):
``u_d', alpha_d', beta_d', q_d', r_d'`` are computed along the controller's
model (docs/law.md §5), whose accelerations differ from the plant's by
``dnu = (wt_u/m11, omega_v/m22, omega_w/m33, wt_q/m55, wt_r/m66)``
(``wt_i = omega_i - what_i``). Hence each virtual control ``X`` contributes
a mismatch ``sum_i dX/dnu_i dnu_i`` to the error dynamics. It vanishes when
``what = omega`` and ``omega_v = omega_w = 0``, not otherwise.

The closed loop *as simulated* (:func:`simulation_rhs`, the twin of
``derivation/closed_loop.py``) is that of any :class:`.controller.Design`
over all 20 states: the plant with its own parameters (``plant_m11`` ..),
driven by the commanded ``tau`` limited to ``+-tau_max`` (Assumption 1,
docs/default_scenario.md D7) or by a held input (zero-order hold), the
shunting states, the projected estimator (docs/law.md §4) and the command
filters on ``q_d``, ``r_d`` (docs/law.md §9), all integrated in every design.
"""
from functools import lru_cache

import sympy as sp

from .controller import (
    as_design,
    command_filter_rhs,
    control_law,
    cross_terms,
    is_xu,
    regulator_terms,
    virtual_controls,
)
from .model import (
    controller_model_rhs,
    estimator_rhs,
    plant_rhs,
    plant_rhs_in_current,
    regulator_rhs,
    rotation,
    total_derivative,
)
from .reference import reference_quantities
from .symbols import symbols
from .tracking_errors import error_variables

__all__ = ["estimation_errors", "model_mismatch", "mismatch_of",
           "closed_loop_rhs", "error_dynamics", "printed_eq35",
           "error_vector", "applied_inputs", "demanded_inputs", "actuator_rhs",
           "seen_by_controller", "simulation_rhs", "recorded_lyapunov",
           "loop_quantities", "recorded_quantities", "path_frame_errors"]


def estimation_errors():
    """``(wt_u, wt_q, wt_r) = omega - what`` for (u, q, r)."""
    s = symbols()
    return (s.omega_u - s.what_u, s.omega_q - s.what_q, s.omega_r - s.what_r)


def model_mismatch():
    """Plant minus model accelerations, dict ``nu_i -> dnu_i`` (docs/law.md §5)."""
    s = symbols()
    plant, model = plant_rhs(), controller_model_rhs()
    return {v: sp.simplify(plant[v] - model[v]) for v in s.nu}


def mismatch_of(expr):
    """``sum_i d expr/d nu_i * dnu_i``: plant minus model derivative of expr."""
    return sum((sp.diff(expr, v) * dv for v, dv in model_mismatch().items()
                if v in expr.free_symbols), sp.Integer(0))


def closed_loop_rhs(variant="corrected"):
    """Right side of the full closed loop, with ``tau`` symbols free.

    Returns
    -------
    dict
        Plant (Eq. 3-4), ``S'`` (Eq. 28 driven by ``e_u, e_q, e_r`` of the
        variant) and ``what'`` (docs/law.md §4). Evaluate at the solved
        ``tau``. The paper's closed loop: no input limits, no projection,
        one vehicle (see :func:`simulation_rhs` for the simulated one).
    """
    _, _, _, e_u, e_q, e_r = virtual_controls(variant)
    rhs = dict(plant_rhs())
    rhs.update(regulator_rhs(e_u, e_q, e_r))
    rhs.update(estimator_rhs(e_u, e_q, e_r))
    return rhs


def error_vector(variant="corrected"):
    """``(e_x, e_y, e_z, e_alpha, e_beta, e_u, e_q, e_r)`` of the variant."""
    ev = error_variables()
    _, _, _, e_u, e_q, e_r = virtual_controls(variant)
    return sp.Matrix([ev["e_x"], ev["e_y"], ev["e_z"], ev["e_alpha"],
                      ev["e_beta"], e_u, e_q, e_r])


@lru_cache(maxsize=None)
def _dyn(variant, regulator):
    s = symbols()
    ev = error_variables()
    ref = reference_quantities()
    v_t, v_p = ref["v_t"], ref["v_p"]
    e_x, e_y, e_z, E = ev["e_x"], ev["e_y"], ev["e_z"], ev["e"]
    e_a, e_b = ev["e_alpha"], ev["e_beta"]
    u_d, q_d, r_d, e_u, e_q, e_r = virtual_controls(variant)
    th = s.theta
    tan_t = sp.tan(th)
    xq, xr = cross_terms(variant)
    Su, Sq, Sr = regulator_terms(variant, regulator)
    wt_u, wt_q, wt_r = estimation_errors()
    if is_xu(variant):
        d1 = d2 = sp.Integer(0)
    else:
        d1, d2 = ev["delta1"], ev["delta2"]
    # Eq. (35) as it should be (no model mismatch, omega_v = omega_w = 0)
    corrected = sp.Matrix([
        -s.k1 * e_x / E + e_u + s.r * e_y - s.q * e_z,
        -s.k2 * e_y / E + e_a - s.r * e_x - e_z * s.r * tan_t,
        -s.k3 * e_z / E - e_b + s.q * e_x + e_y * s.r * tan_t,
        -s.k4 * e_a - e_y + v_t * (e_r * sp.cos(ev["e_psi"]) + d1) / sp.cos(th),
        -s.k5 * e_b + e_z + v_p * (e_q * sp.cos(ev["e_theta"]) + d2),
        -Su - e_x + wt_u / s.m11,
        -Sq - xq + wt_q / s.m55,
        -Sr - xr + wt_r / s.m66,
    ])
    mismatch = _mismatch_rows("xu" if is_xu(variant) else "corrected")
    return {"corrected": corrected, "mismatch": mismatch,
            "derived": corrected + mismatch}


@lru_cache(maxsize=None)
def _mismatch_rows(family):
    ev = error_variables()
    u_d, q_d, r_d, _, _, _ = virtual_controls(family)
    return sp.ImmutableMatrix([0, 0, 0, -mismatch_of(ev["alpha_d"]),
                               -mismatch_of(ev["beta_d"]), -mismatch_of(u_d),
                               -mismatch_of(q_d), -mismatch_of(r_d)])


@lru_cache(maxsize=None)
def _raw(variant):
    # total derivative along the plant with tau free; at tau = Phi(tau) it
    # is the closed-loop derivative. Depends on the variant only through
    # q_d, r_d (the family).
    return total_derivative(error_vector(variant), plant_rhs())


def error_dynamics(variant="corrected", regulator="bio", raw=True):
    """Closed-loop error dynamics: Eq. (35) as derived.

    Parameters
    ----------
    variant : {"corrected", "printed", "xu", "xu_printed"}
    regulator : {"bio", "linear"}
    raw : bool
        Also return ``raw`` (see below).

    Returns
    -------
    dict
        ``corrected``: Eq. (35) as it should be (1/m_ii on the estimation
        errors, ``+e_z`` in the e_beta row, cross terms of the variant's law,
        ``delta1 = delta2 = 0`` for the Xu variants), 8x1 in the order of
        :func:`error_vector`; ``mismatch``: the model-derivative mismatch
        terms (zero when ``what = omega`` and ``omega_v = omega_w = 0``);
        ``derived = corrected + mismatch``, the exact closed loop;
        ``raw``: total derivative of :func:`error_vector` along the plant
        with ``tau`` free (equals ``derived`` at the solved ``tau``); only
        if ``raw=True`` (it is the expensive part).
    """
    out = dict(_dyn(variant, regulator))
    if raw:
        out["raw"] = _raw("xu" if is_xu(variant) else "corrected")
    return out


def printed_eq35():
    """Eq. (35) as printed, 8x1 in the order of :func:`error_vector`.

    Rows 1-3 are printed with ``x_e', y_e', z_e'`` on the left (they are the
    body-frame ``e_x', e_y', e_z'``); row 6 has ``-x_e`` (earth frame
    ``x - x_d``), row 5 ``-e_z``, rows 7-8 the swapped cross terms of Eq. (29)
    and no ``1/m_ii`` anywhere.
    """
    s = symbols()
    ev = error_variables()
    ref = reference_quantities()
    v_t, v_p = ref["v_t"], ref["v_p"]
    e_x, e_y, e_z, E = ev["e_x"], ev["e_y"], ev["e_z"], ev["e"]
    e_a, e_b = ev["e_alpha"], ev["e_beta"]
    th = s.theta
    tan_t = sp.tan(th)
    wt_u, wt_q, wt_r = estimation_errors()
    x_e = s.x - s.x_d
    return sp.Matrix([
        -s.k1 * e_x / E + ev["e_u"] + s.r * e_y - s.q * e_z,
        -s.k2 * e_y / E + e_a - s.r * e_x - e_z * s.r * tan_t,
        -s.k3 * e_z / E - e_b + s.q * e_x + e_y * s.r * tan_t,
        -s.k4 * e_a - e_y + v_t * (ev["e_r"] * sp.cos(ev["e_psi"])
                                   + ev["delta1"]) / sp.cos(th),
        -s.k5 * e_b - e_z + v_p * (ev["e_q"] * sp.cos(ev["e_theta"])
                                   + ev["delta2"]),
        -s.S_u - x_e + wt_u,
        -s.S_q - e_a * v_t * sp.cos(ev["e_psi"]) / sp.cos(th) + wt_q,
        -s.S_r - e_b * v_p * sp.cos(ev["e_theta"]) + wt_r,
    ])


def demanded_inputs(tau=None):
    """What the controller asks of the actuators: the held inputs while the
    zero-order hold is on (``hold > 1/2``), the command ``tau`` otherwise."""
    s = symbols()
    tau = s.tau if tau is None else tau
    return tuple(sp.Piecewise((held, s.hold > sp.Rational(1, 2)), (t, True)) for t, held in zip(tau, s.tau_hold))


def applied_inputs(tau=None, environment="still"):
    """The inputs the plant receives: the demand, through the actuators, within the limits.

    ``applied_i = min(max(a_i, -tau_max_i), tau_max_i)`` (Assumption 1;
    docs/law.md §8, docs/default_scenario.md D7; ``tau_max = inf``: no
    limit), with ``a_i`` the demand (:func:`demanded_inputs`) or, in the
    ocean loop with the actuators on (``actuator_on > 1/2``), the actuator
    state ``tau_act_i`` (docs/environment.md §4).

    Parameters
    ----------
    tau : sequence of 3 expressions, optional
        The commanded inputs; defaults to the input symbols.
    environment : {"still", "ocean"}

    Returns
    -------
    tuple of 3 sympy.Expr
    """
    s = symbols()
    out = []
    for demand, act, t_max in zip(demanded_inputs(tau), s.actuator, s.tau_max):
        produced = demand
        if environment == "ocean":
            produced = sp.Piecewise((act, s.actuator_on > sp.Rational(1, 2)), (demand, True))
        out.append(limited(produced, t_max))
    return tuple(out)


def limited(value, bound):
    """``min(max(value, -bound), bound)``, left unevaluated: SymPy's Min and Max otherwise search their
    arguments, the law's whole expressions, for comparable terms (factor_terms), at every construction and at
    every rebuild by ``xreplace``: two thirds of the REMUS 100 twin's derivation (issue 26)."""
    return sp.Min(sp.Max(value, -bound, evaluate=False), bound, evaluate=False)


def actuator_rhs(tau=None, environment="still"):
    """First-order actuators with rate limits (docs/environment.md §4):
    ``a_i' = min(max((demand_i - a_i) / T_i, -rate_i), rate_i)`` when on, else 0."""
    s = symbols()
    out = {}
    for demand, act, axis in zip(demanded_inputs(tau), s.actuator, "uqr"):
        T, rate = s.all[f"actuator_T_{axis}"], s.all[f"actuator_rate_{axis}"]
        lagged = limited((demand - act) / T, rate)
        out[act] = (sp.Piecewise((lagged, s.actuator_on > sp.Rational(1, 2)), (0, True))
                    if environment == "ocean" else sp.Integer(0))
    return out


def seen_by_controller(expr, design):
    """``expr`` with the plant state replaced by the state the controller sees (the ocean loop)."""
    if design.environment != "ocean":
        return expr
    s = symbols()
    with sp.evaluate(False):  # a rebuilt Min or Max would search its arguments again (:func:`limited`)
        return expr.xreplace(dict(zip(s.plant_state, s.seen)))


@lru_cache(maxsize=None)
def _simulated(design):
    _, q_d, r_d, e_u, e_q, e_r = virtual_controls(design)
    plant = plant_rhs_in_current if design.environment == "ocean" else plant_rhs
    rhs = dict(plant(applied_inputs(environment=design.environment), own_parameters=True))
    controller = dict(regulator_rhs(e_u, e_q, e_r))
    controller.update(estimator_rhs(e_u, e_q, e_r, projected=True))
    controller.update(command_filter_rhs(q_d, r_d))
    rhs.update({k: seen_by_controller(v, design) for k, v in controller.items()})
    rhs.update(actuator_rhs(environment=design.environment))
    return rhs


def simulation_rhs(design="corrected"):
    """Right side of the closed loop as simulated, over all 23 states.

    Parameters
    ----------
    design : str or .controller.Design
        A law family (the paper's design) or a design.

    Returns
    -------
    dict
        State symbol -> derivative: the plant (Eq. 3-4 with the plant's own
        parameters ``plant_*`` and the true disturbances; in the ocean loop
        in a current, :func:`.model.plant_rhs_in_current`) driven by
        :func:`applied_inputs`, the shunting model Eq. (28) driven by the
        design's ``e_u, e_q, e_r`` (integrated in every design, used by the
        law only with the bio regulator), the projected estimator
        (docs/law.md §4), the command filters on ``q_d``, ``r_d``
        (docs/law.md §9; integrated in every design), all on the state the
        controller sees (:func:`seen_by_controller`), and the actuators
        (:func:`actuator_rhs`). ``tau_u, tau_q, tau_r`` are free: evaluate at
        the solved ``tau`` of :func:`.controller.control_law`.
    """
    return dict(_simulated(as_design(design)))


def recorded_lyapunov(design="corrected"):
    """``V5`` as recorded (docs/law.md §7), with the design's errors.

    ``V5 = (e_x^2 + e_y^2 + e_z^2)/2 + (e_alpha^2 + e_beta^2)/2
    + (e_u^2 + e_q^2 + e_r^2)/2 [+ sum S_i^2 / (2 B_j)]
    + sum c_i wt_i^2 / (2 m_ii)`` (Eq. 14, 20, 26, 32, 39 with the weights
    of docs/law.md §7): the S term only with the bio regulator, the plant's
    masses and the true disturbances. It is the paper's V5 in every
    design (with ``V1 = sqrt(1 + |p_e|^2) - 1`` the design's own Lyapunov
    function differs in its first term), in the errors the controller sees.
    """
    s = symbols()
    design = as_design(design)
    ev = error_variables(**design.error_options)
    _, _, _, e_u, e_q, e_r = virtual_controls(design)
    V = (ev["e_x"]**2 + ev["e_y"]**2 + ev["e_z"]**2) / 2
    V += (ev["e_alpha"]**2 + ev["e_beta"]**2) / 2
    V += (e_u**2 + e_q**2 + e_r**2) / 2
    if design.regulator == "bio":
        V += sum(S**2 / (2 * B) for S, B in ((s.S_u, s.B_u), (s.S_q, s.B_q),
                                              (s.S_r, s.B_r)))
    V = seen_by_controller(V, design)
    for c, m, wt in zip((s.c_u, s.c_q, s.c_r),
                        (s.plant_m11, s.plant_m55, s.plant_m66),
                        estimation_errors()):
        V += c / (2 * m) * wt**2
    return V


def loop_quantities(environment="still"):
    """The recorded quantities that are the same for every law, in the loop ``environment``.

    Returns
    -------
    dict
        The true tracking errors ``e_x, e_y, e_z, e_theta, e_psi`` (docs/law.md §1), ``E``,
        ``e_psi_wrapped`` (``e_psi`` wrapped to (-pi, pi], as recorded), ``theta_d, psi_d, v_t,
        v_p``, ``tau_applied`` (:func:`applied_inputs` of the symbols ``tau``), ``tau_demand``,
        the disturbance, the current (earth and body frame), the relative velocity, the measured
        state and ``track_errors`` (:func:`path_frame_errors`, docs/baselines.md §1.1).
    """
    s = symbols()
    ev = error_variables()
    ref = reference_quantities()
    out = {k: ev[k] for k in ("e_x", "e_y", "e_z", "e_theta", "e_psi")}  # the true tracking errors
    out.update({k: ref[k] for k in ("theta_d", "psi_d", "v_t", "v_p")})
    out["e_psi_wrapped"] = sp.atan2(sp.sin(ev["e_psi"]), sp.cos(ev["e_psi"]))
    out["tau_applied"] = sp.Matrix(applied_inputs(environment=environment))
    out["tau_demand"] = sp.Matrix(demanded_inputs())
    out["E"] = sp.sqrt(ev["e_x"]**2 + ev["e_y"]**2 + ev["e_z"]**2)
    out["disturbance"] = sp.Matrix(s.omega)
    out["current"] = sp.Matrix(s.current)
    if environment == "ocean":
        nu_c = rotation().T * sp.Matrix(s.current)
        out["measured"] = sp.Matrix([sp.Piecewise((m, s.measuring > sp.Rational(1, 2)), (x, True))
                                     for m, x in zip(s.measured, s.plant_state)])
    else:
        nu_c = sp.zeros(3, 1)
        out["measured"] = sp.Matrix(s.plant_state)
    out["current_body"] = nu_c
    out["relative_velocity"] = sp.Matrix([s.u - nu_c[0], s.v - nu_c[1], s.w - nu_c[2]])
    out["track_errors"] = path_frame_errors()
    return out


def recorded_quantities(design="corrected"):
    """Every quantity the simulation records or integrates, for one design.

    Parameters
    ----------
    design : str or .controller.Design
        A law family (the paper's design) or a design (a baseline's:
        :func:`.baseline.recorded_quantities`).

    Returns
    -------
    dict
        The errors, virtual controls and rates of
        :func:`.tracking_errors.error_variables` and
        :func:`.controller.control_law` (``e_x .. e_r``, ``u_d .. beta_d``,
        ``u_d_dot .. beta_d_dot``, ``q_d_dot_used``, ``r_d_dot_used``,
        ``G``, ``det``, ``tau``), as the controller sees them, except the
        tracking errors which are the true ones (:func:`loop_quantities`, with
        the other quantities that are the same for every law); ``V5``
        (:func:`recorded_lyapunov`), ``attitude_commands`` (``theta_d, psi_d``)
        and ``rhs`` (:func:`simulation_rhs`, the baselines' states at rest).
        Quantities that contain ``tau`` are to be evaluated at the solved
        ``tau``.
    """
    s = symbols()
    design = as_design(design)
    ev = error_variables(**design.error_options)
    law = control_law(design)
    ref = reference_quantities()
    seen = lambda e: seen_by_controller(e, design)  # noqa: E731
    out = loop_quantities(design.environment)
    out.update({k: seen(ev[k]) for k in ("e_alpha", "e_beta", "alpha_d", "beta_d", "alpha_d_dot", "beta_d_dot")})
    out.update({k: seen(sp.ImmutableMatrix(law[k]) if isinstance(law[k], sp.MatrixBase) else law[k])
                for k in ("e_u", "e_q", "e_r", "u_d", "q_d", "r_d", "u_d_dot", "q_d_dot", "r_d_dot",
                          "q_d_dot_used", "r_d_dot_used", "G", "det", "tau")})
    out["V5"] = recorded_lyapunov(design)
    out["attitude_commands"] = sp.Matrix([ref["theta_d"], ref["psi_d"]])
    # the baselines' states are integrated in every variant; the paper's law leaves them where they start
    out["rhs"] = {**simulation_rhs(design), **{b: sp.Integer(0) for b in s.baseline}}
    return out


def path_frame_errors():
    """``(e_along, e_cross, e_vertical)`` of the true position: ``p - p_d`` on the unit tangent
    ``t = p_d' / |p_d'|``, the horizontal normal ``n = (-y_d', x_d', 0) / v_t`` (to starboard) and
    ``t x n`` (below the path) (docs/baselines.md §1.1)."""
    s = symbols()
    xd1, yd1, zd1 = s.jet[1]
    v_t = sp.sqrt(xd1**2 + yd1**2)
    tangent = sp.Matrix([xd1, yd1, zd1]) / sp.sqrt(xd1**2 + yd1**2 + zd1**2)
    normal = sp.Matrix([-yd1, xd1, 0]) / v_t
    error = sp.Matrix([s.x - s.x_d, s.y - s.y_d, s.z - s.z_d])
    return sp.Matrix([tangent.dot(error), normal.dot(error), tangent.cross(normal).dot(error)])

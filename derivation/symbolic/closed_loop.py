"""Closed loop and the error dynamics, Eq. (35).

The closed loop is the plant (Eq. 3-4, true disturbances) driven by the
implicit law of :mod:`.control`, with the regulator Eq. (28) and the
estimator of SPEC 6. Time derivatives along it are taken with the input
symbols ``tau_u, tau_q, tau_r`` kept free; they equal the closed-loop
derivatives when evaluated at the solved ``tau = (I - G)^{-1} F``.

The derived error dynamics (what Eq. 35 should read) differ from the printed
ones in four places: the disturbance estimation errors carry ``1/m_ii``;
the e_beta row has ``+e_z`` (printed ``-e_z``); the cross terms of the
e_q, e_r rows are paired as in Eq. (27) (printed: swapped, as in Eq. 29);
and the e_u row has ``-e_x`` (printed ``-x_e``, the earth-frame error).

There is one more, structural, difference (not in the paper, not in SPEC):
``u_d', alpha_d', beta_d', q_d', r_d'`` are computed along the controller's
model (SPEC 7), whose accelerations differ from the plant's by
``dnu = (wt_u/m11, omega_v/m22, omega_w/m33, wt_q/m55, wt_r/m66)``
(``wt_i = omega_i - what_i``). Hence each virtual control ``X`` contributes
a mismatch ``sum_i dX/dnu_i dnu_i`` to the error dynamics. It vanishes when
``what = omega`` and ``omega_v = omega_w = 0``, not otherwise.
"""
from functools import lru_cache

import sympy as sp

from .control import cross_terms, is_xu, regulator_terms, virtual_controls
from .dynamics import controller_model_rhs, estimator_rhs, plant_rhs, \
    regulator_rhs, total_derivative
from .errors import error_variables
from .reference import reference_quantities
from .symbols import symbols

__all__ = ["estimation_errors", "model_mismatch", "mismatch_of",
           "closed_loop_rhs", "error_dynamics", "printed_eq35",
           "error_vector"]


def estimation_errors():
    """``(wt_u, wt_q, wt_r) = omega - what`` for (u, q, r)."""
    s = symbols()
    return (s.omega_u - s.what_u, s.omega_q - s.what_q, s.omega_r - s.what_r)


def model_mismatch():
    """Plant minus model accelerations, dict ``nu_i -> dnu_i`` (SPEC 7)."""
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
        variant) and ``what'`` (SPEC 6). Evaluate at the solved ``tau``.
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

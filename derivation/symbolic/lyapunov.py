"""Lyapunov functions V1-V5 (Eq. 14, 20, 26, 32, 39) and their derivatives.

Derived derivatives are total time derivatives along the closed loop of
:func:`.closed_loop.closed_loop_rhs` (``tau`` free: evaluate at the solved
``tau``). Expected forms are the paper's Eq. (15), (19), (25), (27), (31),
(34), (38), (40), (42), corrected where the paper errs, and the printed
forms where it differs.

Departures from the paper
-------------------------
* Eq. (15): the e_z term has ``-v_p sin(e_theta)``, printed
  ``-v_p sin(theta)`` (docs/law.md §1).
* Eq. (31), (34), (38): the disturbance estimation errors enter as
  ``e_i wt_i / m_ii`` (printed without ``1/m_ii``).
* Eq. (39): ``V5`` weights the estimation errors by ``c_i / (2 m_ii)``
  (docs/law.md §4, §7), printed ``c_i / 2``; with the implementable estimator
  ``what_i' = e_i/c_i`` the cross terms cancel and Eq. (42) has no
  ``-c_i wt_i^2`` terms (those need Eq. 41, which needs the unknown omega).
* All derived forms carry the model-mismatch terms of
  :mod:`.closed_loop` (zero when ``what = omega``, ``omega_v = omega_w = 0``).
"""
from functools import lru_cache

import sympy as sp

from .closed_loop import closed_loop_rhs, error_dynamics, estimation_errors
from .controller import cross_terms, is_xu, regulator_terms, virtual_controls
from .model import plant_rhs, total_derivative
from .reference import reference_quantities
from .symbols import symbols
from .tracking_errors import error_variables

__all__ = ["lyapunov", "fg", "paper_A_B", "eq40_printed", "eq27_form",
           "eq43_z", "eq44_gamma"]


def fg(e):
    """``f(e) = max(e, 0)``, ``g(e) = max(-e, 0)`` (after Eq. 28)."""
    return sp.Max(e, 0), sp.Max(-e, 0)


def paper_A_B(variant="corrected"):
    """State-dependent ``A_i``, ``B_i`` defined after Eq. (34).

    Returns
    -------
    tuple of tuple
        ``(A_u, A_q, A_r), (B_u, B_q, B_r)`` with
        ``A_i = (A_j + f(e_i) + g(e_i)) / B_j`` and
        ``B_i = (B_j f(e_i) - D_j g(e_i) - B_j e_i) / B_j``.
    """
    s = symbols()
    _, _, _, e_u, e_q, e_r = virtual_controls(variant)
    As, Bs = [], []
    for e, A, B, D in ((e_u, s.A_u, s.B_u, s.D_u), (e_q, s.A_q, s.B_q, s.D_q),
                       (e_r, s.A_r, s.B_r, s.D_r)):
        f, g = fg(e)
        As.append((A + f + g) / B)
        Bs.append((B * f - D * g - B * e) / B)
    return tuple(As), tuple(Bs)


def _common(variant):
    s = symbols()
    ev = error_variables()
    kpart = -(s.k1 * ev["e_x"]**2 + s.k2 * ev["e_y"]**2
              + s.k3 * ev["e_z"]**2) / ev["e"]
    ab = -s.k4 * ev["e_alpha"]**2 - s.k5 * ev["e_beta"]**2
    delta = sp.Integer(0) if is_xu(variant) else ev["delta"]
    return kpart, ab, delta


def eq27_form(e_u_dot, e_q_dot, e_r_dot, variant="corrected"):
    """Right side of Eq. (27) for given ``e_u', e_q', e_r'``.

    ``e_u (e_x + e_u') + e_r (e_alpha v_t cos e_psi / cos theta + e_r')
    + e_q (e_beta v_p cos e_theta + e_q')`` plus the k-terms and delta.
    """
    s = symbols()
    ev = error_variables()
    ref = reference_quantities()
    kpart, ab, delta = _common(variant)
    _, _, _, e_u, e_q, e_r = virtual_controls(variant)
    return (kpart + ab + e_u * (ev["e_x"] + e_u_dot)
            + e_r * (ev["e_alpha"] * ref["v_t"] * sp.cos(ev["e_psi"])
                     / sp.cos(s.theta) + e_r_dot)
            + e_q * (ev["e_beta"] * ref["v_p"] * sp.cos(ev["e_theta"])
                     + e_q_dot) + delta)


def eq40_printed(wt_dots):
    """Eq. (40) as printed, for given estimation-error rates ``wt_i'``.

    ``V4'`` of Eq. (38) (printed, no ``1/m_ii``)
    ``+ sum c_i wt_i wt_i'``.
    """
    s = symbols()
    wt = estimation_errors()
    c = (s.c_u, s.c_q, s.c_r)
    _, _, _, e_u, e_q, e_r = virtual_controls("corrected")
    kpart, ab, delta = _common("corrected")
    A, _ = paper_A_B()
    S = (s.S_u, s.S_q, s.S_r)
    return (kpart + ab - sum(a * x**2 for a, x in zip(A, S)) + delta
            + sum(w * (e + ci * wd) for w, e, ci, wd in
                  zip(wt, (e_u, e_q, e_r), c, wt_dots)))


def eq43_z():
    """The vector ``z`` defined before Eq. (43) (11 entries)."""
    s = symbols()
    ev = error_variables()
    sq = sp.sqrt(ev["e"])
    return sp.Matrix([ev["e_x"] / sq, ev["e_y"] / sq, ev["e_z"] / sq,
                      ev["e_alpha"], ev["e_beta"], s.S_u, s.S_q, s.S_r,
                      *estimation_errors()])


def eq44_gamma(printed=True):
    """Symbols of the min in Eq. (44) (printed: no ``k5``)."""
    s = symbols()
    A, _ = paper_A_B()
    base = [s.k1, s.k2, s.k3, s.k4] + ([] if printed else [s.k5])
    return base + list(A) + [s.c_u, s.c_q, s.c_r]


@lru_cache(maxsize=None)
def _vfuncs(family):
    """V1..V5 and their derivatives; they depend on the family only."""
    s = symbols()
    ev = error_variables()
    _, _, _, e_u, e_q, e_r = virtual_controls(family)
    wt = estimation_errors()
    m = (s.m11, s.m55, s.m66)
    c = (s.c_u, s.c_q, s.c_r)
    S = (s.S_u, s.S_q, s.S_r)
    B = (s.B_u, s.B_q, s.B_r)
    V1 = (ev["e_x"]**2 + ev["e_y"]**2 + ev["e_z"]**2) / 2
    V2 = V1 + (ev["e_alpha"]**2 + ev["e_beta"]**2) / 2
    V3 = V2 + (e_u**2 + e_q**2 + e_r**2) / 2
    V4 = V3 + sum(x**2 / b for x, b in zip(S, B)) / 2
    V5 = V4 + sum(ci * w**2 / (2 * mi) for ci, w, mi in zip(c, wt, m))
    V5_printed = V4 + sum(ci * w**2 for ci, w in zip(c, wt)) / 2
    rhs = closed_loop_rhs(family)
    plant = plant_rhs()
    # the total derivative is linear: differentiate each increment once
    Vdot = {1: total_derivative(V1, plant)}
    Vdot[2] = Vdot[1] + total_derivative(V2 - V1, plant)
    Vdot[3] = Vdot[2] + total_derivative(V3 - V2, rhs)
    Vdot[4] = Vdot[3] + total_derivative(V4 - V3, rhs)
    Vdot[5] = Vdot[4] + total_derivative(V5 - V4, rhs)
    return {1: V1, 2: V2, 3: V3, 4: V4, 5: V5}, V5_printed, Vdot


@lru_cache(maxsize=None)
def _lyap(variant):
    s = symbols()
    ev = error_variables()
    ref = reference_quantities()
    _, _, _, e_u, e_q, e_r = virtual_controls(variant)
    wt = estimation_errors()
    m = (s.m11, s.m55, s.m66)
    c = (s.c_u, s.c_q, s.c_r)
    sig = (s.sigma_u, s.sigma_q, s.sigma_r)
    what = (s.what_u, s.what_q, s.what_r)
    S = (s.S_u, s.S_q, s.S_r)
    E = (e_u, e_q, e_r)
    Vs, V5_printed, Vdot = _vfuncs("xu" if is_xu(variant) else "corrected")
    dyn = error_dynamics(variant, raw=False)
    mis = dyn["mismatch"]
    corr = dyn["corrected"]
    vec = [ev["e_alpha"], ev["e_beta"], e_u, e_q, e_r]
    mis2 = vec[0] * mis[3] + vec[1] * mis[4]
    mis3 = mis2 + sum(x * y for x, y in zip(vec[2:], mis[5:]))
    kpart, ab, delta = _common(variant)
    sin, cos = sp.sin, sp.cos
    v_t, v_p = ref["v_t"], ref["v_p"]
    th, thd = s.theta, ref["theta_d"]
    e_x, e_y, e_z = ev["e_x"], ev["e_y"], ev["e_z"]
    cpsi = cos(ev["e_psi"])
    head = (e_x * (s.u - v_p * sin(thd) * sin(th) - v_t * cos(th) * cpsi)
            + e_y * (s.v + v_t * sin(ev["e_psi"])))
    tail = -v_t * sin(th) * (cpsi - 1)
    d1, d2 = ((0, 0) if is_xu(variant) else (ev["delta1"], ev["delta2"]))
    A_i, B_i = paper_A_B(variant)
    Sreg = regulator_terms(variant, "bio")
    xq, xr = cross_terms(variant)
    eq31 = kpart + ab - sum(x * e for x, e in zip(Sreg, E)) + delta
    wterm = sum(e * w / mi for e, w, mi in zip(E, wt, m))
    wterm_p = sum(e * w for e, w in zip(E, wt))
    eq34 = (kpart + ab - sum(a * x**2 for a, x in zip(A_i, S))
            + sum(b * x for b, x in zip(B_i, S)) + delta)
    eq38 = kpart + ab - sum(a * x**2 for a, x in zip(A_i, S)) + delta
    leak = sum(ci * sg * w * wh / mi
               for ci, sg, w, wh, mi in zip(c, sig, wt, what, m))
    expected = {
        "eq15": head + e_z * (s.w - v_p * sin(ev["e_theta"]) + tail),
        "eq19": kpart + e_u * e_x + ev["e_alpha"] * e_y - ev["e_beta"] * e_z,
        "eq25": (kpart + ab + e_u * e_x
                 + ev["e_alpha"] * v_t / cos(th) * (E[2] * cpsi + d1)
                 + ev["e_beta"] * v_p * (E[1] * cos(ev["e_theta"]) + d2)),
        "eq27": eq27_form(corr[5], corr[6], corr[7], variant),
        "eq31": eq31 + wterm,
        "eq34": eq34 + wterm,
        "eq38": eq38 + wterm,
        "eq42": eq38,
        "V5dot": eq38 + leak,
    }
    printed = {
        "eq15": head + e_z * (s.w - v_p * sin(th) + tail),
        "eq31": eq31 + wterm_p,
        "eq34": eq34 + wterm_p,
        "eq38": eq38 + wterm_p,
        "eq42": eq38 - sum(ci * w**2 for ci, w in zip(c, wt)),
    }
    return {"V": dict(Vs), "V5_printed": V5_printed, "Vdot": dict(Vdot),
            "mismatch": {1: sp.Integer(0), 2: mis2, 3: mis3, 4: mis3,
                         5: mis3},
            "expected": expected, "printed": printed,
            "cross": (xq, xr)}


def lyapunov(variant="corrected"):
    """Lyapunov functions, derived derivatives and expected forms.

    Parameters
    ----------
    variant : {"corrected", "printed", "xu", "xu_printed"}
        Control law (bio-inspired regulator). For the Xu variants the
        ``delta`` terms are zero (Eq. 49).

    Returns
    -------
    dict
        ``V``: {1..5: V_k} (Eq. 14, 20, 26, 32 and 39 with the weights
        ``c_i/(2 m_ii)``); ``V5_printed`` (weights ``c_i/2``); ``Vdot``:
        {k: total derivative along the closed loop, ``tau`` free};
        ``mismatch``: {k: model-mismatch part of ``Vdot[k]``};
        ``expected``: corrected ``eq15, eq19, eq25, eq27, eq31, eq34,
        eq38, eq42`` and ``V5dot`` (= eq42 + sigma leakage term); ``eq27``
        is Eq. (27) with the closed-loop ``e_u', e_q', e_r'`` of Eq. (35)
        (corrected, no mismatch) substituted, so it equals ``eq31``;
        ``printed``: ``eq15, eq31, eq34, eq38, eq42`` as printed.

    Notes
    -----
    Identities (tested): ``Vdot[1] = eq15 = eq19``;
    ``Vdot[2] = eq25 + mismatch[2]``; at the solved ``tau``,
    ``Vdot[3] = eq27 + mismatch[3] = eq31 + mismatch[3]``, ``Vdot[4] = eq34 + mismatch[4]``
    (any B, D), ``= eq38 + mismatch`` when ``B = D``, and
    ``Vdot[5] = V5dot + mismatch[5]`` when ``B = D``.
    """
    return dict(_lyap(variant))

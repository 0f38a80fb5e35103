"""Errata checks for the control law and the stability proof (Eq. 27-52).

Same conventions as :mod:`.checks_model`. Closed-loop quantities are
evaluated at the solved input ``tau = (I - G)^{-1} F`` (docs/law.md §5).
"""
import numpy as np
import sympy as sp

from .checks_model import CORRECT, MISPRINT, SUBSTANTIVE, TOL, printed_vs_derived
from .closed_loop import error_dynamics, estimation_errors, printed_eq35
from .controller import control_law, cross_terms
from .lyapunov import eq27_form, eq40_printed, eq43_z, eq44_gamma, fg, lyapunov, paper_A_B
from .model import plant_rhs, total_derivative
from .numeric import compile_expr, evaluate, max_rel_error, on_track_point, random_points, solve_tau
from .symbols import symbols
from .tracking_errors import error_variables

__all__ = ["closed_loop_sample", "check_eq27", "check_eq29", "check_eq52",
           "check_eq31", "check_eq35", "check_eq37", "check_eq34",
           "check_eq41", "check_eq42", "check_eq43", "check_eq44",
           "check_eq45", "check_eq46", "check_eq51", "check_mismatch",
           "check_decoupling"]


def closed_loop_sample(variant="corrected", n=200, seed=0, ideal=False,
                       b_eq_d=True, sigma_zero=True, regulator="bio",
                       **kw):
    """Random points with ``tau`` solved from the implicit law.

    Parameters
    ----------
    ideal : bool
        Set ``what = omega`` and ``omega_v = omega_w = 0`` (no mismatch).
    b_eq_d : bool
        Set ``D_j = B_j`` (Eq. 36-38 assume it).
    sigma_zero : bool
        No estimator leakage.
    **kw
        Passed to :func:`.numeric.random_points`.
    """
    p = random_points(n, seed, **kw)
    if ideal:
        for c in "uqr":
            p[f"what_{c}"] = p[f"omega_{c}"].copy()
        p["omega_v"] = np.zeros(n)
        p["omega_w"] = np.zeros(n)
    if b_eq_d:
        for c in "uqr":
            p[f"D_{c}"] = p[f"B_{c}"].copy()
    if sigma_zero:
        for c in "uqr":
            p[f"sigma_{c}"] = np.zeros(n)
    law = control_law(variant, regulator)
    return solve_tau(compile_expr(law["G"]), compile_expr(law["F"]), p)


def _vdot_residual(variant, k, key, p, printed=False):
    ly = lyapunov(variant)
    d = evaluate(ly["Vdot"][k] - ly["mismatch"][k], p)
    exp = (ly["printed"] if printed else ly["expected"])[key]
    return max_rel_error(d, evaluate(exp, p))


def check_eq27(n=200, seed=21):
    """Eq. (27): pairing e_r with the e_alpha term, e_q with the e_beta term."""
    ly = lyapunov()
    p = random_points(n, seed, omega_v=0.0, omega_w=0.0)
    raw = error_dynamics()["raw"]
    form = eq27_form(raw[5], raw[6], raw[7])
    err = max_rel_error(evaluate(ly["Vdot"][3], p), evaluate(form, p))
    return {"verdict": CORRECT if err < TOL else SUBSTANTIVE,
            "details": {"max_rel_err": err}}


def _swap_check(good, bad, n, seed):
    pg = closed_loop_sample(good, n, seed)
    pb = closed_loop_sample(bad, n, seed)
    e_good = _vdot_residual(good, 3, "eq31", pg)
    e_bad = _vdot_residual(bad, 3, "eq31", pb)
    xq_p, xr_p = cross_terms(bad)
    xq_c, xr_c = cross_terms(good)
    return e_good, e_bad, (xq_p, xr_p, xq_c, xr_c)


def check_eq29(n=200, seed=22):
    """Eq. (29): swapped cross terms break the cancellation of Eq. (27)/(31)."""
    e_good, e_bad, (xq_p, xr_p, _, _) = _swap_check("corrected", "printed",
                                                    n, seed)
    s = symbols()
    p = random_points(n, seed)
    pr = printed_eq35()
    wt = estimation_errors()
    row7 = max_rel_error(evaluate(pr[6], p),
                         evaluate(-s.S_q - xq_p + wt[1], p))
    row8 = max_rel_error(evaluate(pr[7], p),
                         evaluate(-s.S_r - xr_p + wt[2], p))
    in_eq35 = row7 < TOL and row8 < TOL
    if e_good < TOL and e_bad > 1e-6:
        verdict = SUBSTANTIVE if in_eq35 else MISPRINT
    else:
        verdict = CORRECT if e_bad < TOL else SUBSTANTIVE
    return {"verdict": verdict,
            "details": {"V3dot_vs_eq31_corrected_law": e_good,
                        "V3dot_vs_eq31_printed_law": e_bad,
                        "eq35_rows_7_8_use_the_swapped_terms": in_eq35}}


def check_eq52(n=200, seed=23):
    """Eq. (52): the appendix law repeats the swap of Eq. (29)."""
    p = closed_loop_sample("xu", n, seed, angle_error_max=1.2)
    pb = closed_loop_sample("xu_printed", n, seed, angle_error_max=1.2)
    e_good = _vdot_residual("xu", 3, "eq31", p)
    e_bad = _vdot_residual("xu_printed", 3, "eq31", pb)
    verdict = (SUBSTANTIVE if e_bad > 1e-6 else CORRECT) if e_good < TOL \
        else SUBSTANTIVE
    return {"verdict": verdict,
            "details": {"V3dot_vs_eq31_corrected_xu": e_good,
                        "V3dot_vs_eq31_printed_eq52": e_bad}}


def check_eq31(n=200, seed=24):
    """Eq. (31): the estimation errors enter as ``e_i wt_i / m_ii``."""
    p = closed_loop_sample("corrected", n, seed)
    e_c = _vdot_residual("corrected", 3, "eq31", p)
    e_p = _vdot_residual("corrected", 3, "eq31", p, printed=True)
    verdict = printed_vs_derived(e_c, e_p)
    return {"verdict": verdict,
            "details": {"max_rel_err_with_1/m_ii": e_c,
                        "max_rel_err_printed": e_p}}


def check_eq35(n=200, seed=25):
    """Eq. (35) printed vs derived, row by row (also with ``m_ii = 1``)."""
    dyn = error_dynamics()
    pr = printed_eq35()
    p = closed_loop_sample("corrected", n, seed)
    raw_ok = max_rel_error(evaluate(dyn["raw"], p),
                           evaluate(dyn["derived"], p)) < TOL
    names = ["e_x", "e_y", "e_z", "e_alpha", "e_beta", "e_u", "e_q", "e_r"]
    rows, rows_m1 = {}, {}
    p1 = dict(p)
    for k in ("m11", "m55", "m66"):
        p1[k] = np.ones_like(p[k])
    for i, nm in enumerate(names):
        rows[nm] = max_rel_error(evaluate(pr[i], p),
                                 evaluate(dyn["corrected"][i], p))
        rows_m1[nm] = max_rel_error(evaluate(pr[i], p1),
                                    evaluate(dyn["corrected"][i], p1))
    bad = [k for k, v in rows.items() if v > 1e-6]
    verdict = CORRECT if not bad else (MISPRINT if raw_ok else SUBSTANTIVE)
    return {"verdict": verdict,
            "details": {"derived_equals_closed_loop": raw_ok,
                        "rows_that_differ": bad,
                        "rows_that_differ_with_m_ii_1":
                            [k for k, v in rows_m1.items() if v > 1e-6]}}


def check_eq37():
    """Eq. (36)-(37): f - g - e = 0 needs ``g(e) = -e`` for ``e < 0``."""
    e = sp.Symbol("e_i", real=True)
    f, g = fg(e)
    neg = sp.Symbol("a", positive=True)
    true_neg = sp.simplify((f - g - e).subs(e, -neg))
    true_pos = sp.simplify((f - g - e).subs(e, neg))
    printed_neg = sp.simplify((0 - e - e).subs(e, -neg))  # g(e_i) = e_i
    ok = true_neg == 0 and true_pos == 0
    verdict = (CORRECT if printed_neg == 0 else MISPRINT) if ok \
        else SUBSTANTIVE
    return {"verdict": verdict,
            "details": {"f-g-e (e>0)": str(true_pos),
                        "f-g-e (e<0)": str(true_neg),
                        "printed f-g-e (e<0, g=e)": str(printed_neg)}}


def check_eq34(n=200, seed=26):
    """Eq. (33)-(34) for any B, D; B_i = 0 iff B_j = D_j; Eq. (38)."""
    p = closed_loop_sample("corrected", n, seed, b_eq_d=False)
    e34 = _vdot_residual("corrected", 4, "eq34", p)
    pe = closed_loop_sample("corrected", n, seed)
    e38 = _vdot_residual("corrected", 4, "eq38", pe)
    _, B_i = paper_A_B()
    b_eq = float(max(np.max(np.abs(evaluate(b, pe))) for b in B_i))
    b_ne = float(min(np.max(np.abs(evaluate(b, p))) for b in B_i))
    ok = e34 < TOL and e38 < TOL and b_eq < 1e-12 and b_ne > 1e-6
    return {"verdict": CORRECT if ok else SUBSTANTIVE,
            "details": {"max_rel_err_eq34_any_BD": e34,
                        "max_rel_err_eq38_B_eq_D": e38,
                        "max|B_i| (B=D)": b_eq, "max|B_i| (B!=D)": b_ne,
                        "note": "with 1/m_ii on the estimation errors"}}


def check_eq41():
    """Eq. (41) is a law for ``wt`` and needs the unknown disturbance."""
    s = symbols()
    ev = error_variables()
    e_i = {"u": ev["e_u"], "q": ev["e_q"], "r": ev["e_r"]}
    dep = {}
    for c in "uqr":
        om = s.all[f"omega_{c}"]
        wh = s.all[f"what_{c}"]
        ci = s.all[f"c_{c}"]
        wt = om - wh
        wt_dot = -wt - e_i[c] / ci          # Eq. (41)
        what_dot = -wt_dot                  # omega constant
        dep[c] = sp.diff(what_dot, om) != 0
    return {"verdict": SUBSTANTIVE if all(dep.values()) else CORRECT,
            "details": {"what_dot_depends_on_omega": dep,
                        "implied_law": "what_i' = (omega_i - what_i) "
                                       "+ e_i / c_i"}}


def check_eq42(n=200, seed=27):
    """What Eq. (42) does and does not give."""
    s = symbols()
    ly = lyapunov()
    wt = estimation_errors()
    c = (s.c_u, s.c_q, s.c_r)
    ev = error_variables()
    E = (ev["e_u"], ev["e_q"], ev["e_r"])
    # (a) printed algebra: Eq. (41) into Eq. (40) gives Eq. (42)
    dots41 = [-w - e / ci for w, e, ci in zip(wt, E, c)]
    alg = sp.expand(eq40_printed(dots41) - ly["printed"]["eq42"]) == 0
    # (b) implementable estimator: derived V5' (weights c_i/(2 m_ii), docs/law.md §7)
    p = closed_loop_sample("corrected", n, seed)
    e_c = _vdot_residual("corrected", 5, "V5dot", p)
    e_p = _vdot_residual("corrected", 5, "eq42", p, printed=True)
    diff = sp.expand(ly["expected"]["eq42"] - ly["printed"]["eq42"]
                     - sum(ci * w**2 for ci, w in zip(c, wt)))
    ok = alg and e_c < TOL and e_p > 1e-6 and diff == 0
    return {"verdict": SUBSTANTIVE if ok else CORRECT,
            "details": {"eq41_into_eq40_gives_eq42": alg,
                        "derived_V5dot_vs_no_wt2_form": e_c,
                        "derived_V5dot_vs_printed_eq42": e_p,
                        "printed_minus_derived": "-sum c_i wt_i^2"
                        if diff == 0 else str(diff)}}


def check_eq43(n=200, seed=28):
    """Eq. (43) ``2 V5' = |z|^2``: not an identity (nor is ``2 V5 = |z|^2``)."""
    ly = lyapunov()
    z = eq43_z()
    z2 = (z.T * z)[0]
    p = random_points(n, seed)
    lhs = 2 * evaluate(ly["printed"]["eq42"], p)
    rhs = evaluate(z2, p)
    e_dot = max_rel_error(lhs, rhs)
    e_v = max_rel_error(2 * evaluate(ly["V5_printed"], p), rhs)
    # sign: with delta = 0 the printed V5' is <= 0 while |z|^2 > 0
    nd = evaluate(ly["printed"]["eq42"] - error_variables()["delta"], p)
    frac_sign = float(np.mean((nd <= 0) & (rhs > 0)))
    verdict = SUBSTANTIVE if (e_dot > 1e-6 and e_v > 1e-6) else CORRECT
    return {"verdict": verdict,
            "details": {"2V5dot_vs_|z|^2": e_dot, "2V5_vs_|z|^2": e_v,
                        "fraction_of_points_with_opposite_sign": frac_sign}}


def check_eq44():
    """Eq. (44) ``V5' <= -2 gamma V5 + delta`` fails; gamma omits k5."""
    s = symbols()
    ly = lyapunov()
    ev = error_variables()
    law = control_law()
    p = on_track_point(1.0, u=1.5, q=0.3, r=-0.2)
    p = solve_tau(compile_expr(law["G"]), compile_expr(law["F"]), p)
    vals = {k: float(evaluate(ex, p)[0]) for k, ex in (
        ("e_u", ev["e_u"]), ("e_q", ev["e_q"]), ("e_r", ev["e_r"]),
        ("e_alpha", ev["e_alpha"]), ("e_beta", ev["e_beta"]),
        ("delta", ev["delta"]), ("V5", ly["V"][5]),
        ("V5dot", ly["Vdot"][5]))}
    gamma_syms = eq44_gamma(printed=True)
    # A_i >= A_j / B_j; any gamma > 0 gives the same conclusion
    gam = min([float(p[str(g)][0]) for g in gamma_syms
               if isinstance(g, sp.Symbol)]
              + [float(p[f"A_{c}"][0] / p[f"B_{c}"][0]) for c in "uqr"])
    violated = vals["V5dot"] > -2 * gam * vals["V5"] + vals["delta"] + 1e-9
    k5_missing = s.k5 not in gamma_syms
    verdict = SUBSTANTIVE if violated else (MISPRINT if k5_missing
                                           else CORRECT)
    vals.update({"gamma_lower_bound": gam, "inequality_violated": violated,
                 "k5_missing_from_gamma": k5_missing})
    return {"verdict": verdict, "details": vals}


def check_eq45():
    """Eq. (45): comparison lemma; ``delta`` must be a constant bound."""
    tt = sp.Symbol("tt", nonnegative=True)
    g, dbar, V0 = sp.symbols("gamma delta_bar V0", positive=True)
    V = sp.Function("V")
    sol = sp.dsolve(sp.Eq(V(tt).diff(tt), -2 * g * V(tt) + dbar), V(tt),
                    ics={V(0): V0}).rhs
    bound = V0 * sp.exp(-2 * g * tt) + dbar / (2 * g)
    gap = sp.simplify(bound - sol)         # = dbar/(2g) e^{-2 g t} >= 0
    holds_const = sp.simplify(gap - dbar / (2 * g) * sp.exp(-2 * g * tt)) == 0
    # delta(t) = 1 on [0, 1), 0 after; V0 = 0, gamma = 1: at t = 1 the
    # printed bound with the signal delta(1) = 0 gives 0, but V(1) > 0.
    V1 = float(sol.subs({dbar: 1, V0: 0, g: 1, tt: 1}))
    printed_at_1 = float(bound.subs({dbar: 0, V0: 0, g: 1, tt: 1}))
    fails_signal = V1 > printed_at_1
    verdict = (MISPRINT if fails_signal else CORRECT) if holds_const \
        else SUBSTANTIVE
    return {"verdict": verdict,
            "details": {"solution": str(sol), "bound_minus_solution": str(gap),
                        "holds_with_constant_bound": holds_const,
                        "V(1) with step delta": V1,
                        "printed bound with delta(1)=0": printed_at_1}}


def check_eq46():
    """Eq. (46) does not follow: V5 contains e_u, e_q, e_r, z does not."""
    ly = lyapunov()
    z = eq43_z()
    p = on_track_point(1.0, u=1.5, q=0.3, r=-0.2)
    z0 = float(np.sqrt(evaluate((z.T * z)[0], p)[0]))
    V5 = float(evaluate(ly["V"][5], p)[0])
    does_not_follow = z0 < 1e-12 and V5 > 1e-6
    return {"verdict": SUBSTANTIVE if does_not_follow else CORRECT,
            "details": {"|z| at an e_u/e_q/e_r-only state": z0, "V5": V5}}


def check_eq51():
    """Eq. (51): ``e_u'`` twice (the second should be ``e_r'``), ``x_e``."""
    Eu, Eq_, Er, Ex, Xe, Cr, Cq, dEu, dEq, dEr = sp.symbols(
        "Eu Eq Er Ex Xe Cr Cq dEu dEq dEr", real=True)
    printed = Eu * (Xe + dEu) + Eu * (Cr + dEu) + Eq_ * (Cq + dEq)
    derived = Eu * (Ex + dEu) + Er * (Cr + dEr) + Eq_ * (Cq + dEq)
    fixed = printed.subs(Xe, Ex) - Eu * (Cr + dEu) + Er * (Cr + dEr)
    diff = sp.expand(printed - derived)
    ok_fix = sp.expand(fixed - derived) == 0
    verdict = CORRECT if diff == 0 else (MISPRINT if ok_fix else SUBSTANTIVE)
    return {"verdict": verdict, "details": {"printed_minus_derived": str(diff)}}


def check_mismatch(n=200, seed=29):
    """Model-based derivatives: mismatch terms absent from Eq. (31)-(42)."""
    s = symbols()
    dyn = error_dynamics()
    mis = dyn["mismatch"]
    p = closed_loop_sample("corrected", n, seed)
    pi = closed_loop_sample("corrected", n, seed, ideal=True)
    size = float(np.max(np.abs(evaluate(mis, p))))
    size_ideal = float(np.max(np.abs(evaluate(mis, pi))))
    # the true q_d' depends on the unknown disturbances
    q_d = error_variables()["q_d"]
    true_qd = total_derivative(q_d, plant_rhs())
    dep = [str(w) for w in s.omega if sp.diff(true_qd, w) != 0]
    verdict = SUBSTANTIVE if (size > 1e-6 and size_ideal < 1e-9 and dep) \
        else CORRECT
    return {"verdict": verdict,
            "details": {"max|mismatch| (random)": size,
                        "max|mismatch| (what=omega, omega_v=omega_w=0)":
                            size_ideal,
                        "true q_d' depends on": dep}}


def check_decoupling():
    """docs/law.md §5: det(I - G) = (1 - G_qq)(1 - G_rr); zero and sign change."""
    law = control_law()
    G = law["G"]
    first_row_zero = all(x == 0 for x in G[0, :])
    G_rq_zero = G[2, 1] == 0
    G_qr_zero = G[1, 2] == 0
    det_fn = compile_expr(law["det"])
    fac = compile_expr((1 - G[1, 1]) * (1 - G[2, 2]))
    pts = random_points(200, 30)
    fac_err = max_rel_error(det_fn(pts), fac(pts))
    m11, m22 = 215.0, 265.0
    u_star = m22 / m11 * 1.0
    track = float(det_fn(on_track_point(1.0))[0])
    at_star = float(det_fn(on_track_point(1.0, u=u_star))[0])
    near = det_fn(on_track_point(1.0, u=np.array([u_star - 0.01, u_star,
                                                  u_star + 0.01]), n=3))
    corner_p = float(det_fn(on_track_point(1.0, e_psi=np.pi / 2))[0])
    corner_m = float(det_fn(on_track_point(1.0, e_psi=-np.pi / 2))[0])
    dive = float(det_fn(on_track_point(1.0, u=np.sqrt(1.01), z_d1=0.1,
                                       theta=-np.arctan(0.1)))[0])
    sign_change = track > 0 and corner_p < 0 and corner_m < 0
    verdict = SUBSTANTIVE if sign_change and abs(at_star) < 1e-12 \
        else CORRECT
    return {"verdict": verdict,
            "details": {"G_first_row_zero": first_row_zero,
                        "G_rq_zero": G_rq_zero, "G_qr_zero": G_qr_zero,
                        "det_equals_(1-Gqq)(1-Grr)_max_rel_err": fac_err,
                        "det_on_track_1mps": track,
                        "u_star=(m22/m11)v_t": u_star,
                        "det_at_u_star": at_star,
                        "det_at_u_star-0.01,u_star,+0.01": near.tolist(),
                        "det_after_corner_e_psi=+90": corner_p,
                        "det_after_corner_e_psi=-90": corner_m,
                        "det_on_track_diving_at_theta_d=-5.7deg": dive}}

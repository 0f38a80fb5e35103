"""Errata checks for Sections 2, 3 (Steps 1-2), 5 and the appendix Eq. (47).

Every check recomputes its verdict from the mathematics. A check returns a
dict with ``verdict`` (``"correct"``, ``"misprint"`` or
``"substantive error"``) and ``details`` (numbers, flags, strings).

Verdict meaning
---------------
correct
    The printed statement agrees with the derivation.
misprint
    The printed statement is wrong, but a local fix (a symbol, a sign, a
    factor, a unit) restores it and the paper's argument survives.
substantive error
    The printed statement is false and what depends on it does not follow
    (or the paper relies on something it cannot have).
"""
import numpy as np
import sympy as sp

from .lyapunov import lyapunov
from .model import body_rates, plant_rhs, printed_J, rotation, total_derivative
from .numeric import evaluate, max_rel_error, on_track_point, random_points
from .reference import jet_at, printed_eq5_psi_d, reference_quantities, switch_points, trajectory_pieces
from .symbols import symbols, t
from .tracking_errors import eq8_derived, eq8_expected, error_variables, xu_virtual_controls

CORRECT, MISPRINT, SUBSTANTIVE = "correct", "misprint", "substantive error"
TOL = 1e-9


def printed_vs_derived(err_expected, err_printed):
    """Verdict when a derived quantity is held against the expected and the printed form.

    The expected (correct) form must match (else the derivation disagrees:
    substantive); the printed form then decides between correct and misprint.
    """
    if err_expected >= TOL:
        return SUBSTANTIVE
    return CORRECT if err_printed < TOL else MISPRINT

__all__ = ["CORRECT", "MISPRINT", "SUBSTANTIVE", "TOL", "check_eq1",
           "check_eq5", "check_eq8", "check_m33", "check_units",
           "check_reference", "check_eq15", "check_eq19", "check_eq25",
           "check_eq47"]


def _is_zero_matrix(M):
    return all(sp.simplify(x) == 0 for x in M)


def check_eq1():
    """Eq. (1): the printed ``J`` is ``R^T``, the inverse of Eq. (3)'s map."""
    s = symbols()
    J, R = printed_J(), rotation()
    is_RT = _is_zero_matrix(J - R.T)
    is_R = _is_zero_matrix(J - R)
    eq3 = sp.Matrix([
        s.u * sp.cos(s.psi) * sp.cos(s.theta) - s.v * sp.sin(s.psi)
        + s.w * sp.cos(s.psi) * sp.sin(s.theta),
        s.u * sp.sin(s.psi) * sp.cos(s.theta) + s.v * sp.cos(s.psi)
        + s.w * sp.sin(s.psi) * sp.sin(s.theta),
        -s.u * sp.sin(s.theta) + s.w * sp.cos(s.theta)])
    eq3_is_R = _is_zero_matrix(R * sp.Matrix([s.u, s.v, s.w]) - eq3)
    verdict = CORRECT if is_R else (MISPRINT if is_RT and eq3_is_R
                                    else SUBSTANTIVE)
    return {"verdict": verdict,
            "details": {"J_equals_R_transpose": is_RT, "J_equals_R": is_R,
                        "eq3_equals_R_nu": eq3_is_R}}


def check_eq5():
    """Eq. (5): ``arctan(yd'/xd')`` vs ``atan2`` on the Section 5 legs."""
    ref = reference_quantities()
    s = symbols()
    legs = []
    for t0, t1, _ in trajectory_pieces("corrected"):
        jet = jet_at(0.5 * (t0 + t1))
        a2 = float(ref["psi_d"].subs({s.x_d1: jet["x_d1"],
                                      s.y_d1: jet["y_d1"]}))
        xd1 = jet["x_d1"] if jet["x_d1"] != 0 else 1e-300
        at = float(printed_eq5_psi_d().subs({s.x_d1: xd1,
                                             s.y_d1: jet["y_d1"]}))
        off = (a2 - at + np.pi) % (2 * np.pi) - np.pi
        if abs(abs(off) - np.pi) < 1e-9:
            legs.append((t0, t1))
    return {"verdict": MISPRINT if legs else CORRECT,
            "details": {"legs_off_by_pi": legs}}


def check_eq8(n=200, seed=11):
    """Eq. (8) from ``e = R^T (p - p_d)`` and Eq. (3); the roll rate."""
    s = symbols()
    pts = random_points(n, seed)
    der = eq8_derived()
    e_ref = max_rel_error(evaluate(der, pts), evaluate(eq8_expected(), pts))
    e_pr = max_rel_error(evaluate(der, pts),
                         evaluate(eq8_expected("printed"), pts))
    R = rotation()
    Rdot = total_derivative(R, {s.theta: s.q, s.psi: s.r / sp.cos(s.theta)})
    w = body_rates()
    skew = sp.Matrix([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    roll_ok = _is_zero_matrix(R.T * Rdot - skew)
    if e_ref < TOL and roll_ok:
        verdict = CORRECT if e_pr < TOL else MISPRINT
    else:
        verdict = SUBSTANTIVE
    return {"verdict": verdict,
            "details": {"max_rel_err_reference_speeds": e_ref,
                        "max_rel_err_printed_speeds": e_pr,
                        "body_rates_are_(-r tan theta, q, r)": roll_ok}}


# Dimensions as (M, L, T) exponents.
_KG, _KGM2 = (1, 0, 0), (1, 2, 0)
_FORCE, _MOMENT = (1, 1, -2), (1, 2, -2)
_VEL, _ANG = (0, 1, -1), (0, 0, -1)


def _div(a, b, k=1):
    return tuple(x - k * y for x, y in zip(a, b))


def check_m33():
    """Eq. (4): ``m33 = m - N_rdot`` mixes kg and kg m^2 (heave: Z_wdot)."""
    need = _div(_FORCE, _div(_VEL, (0, 0, 1)))   # force / acceleration
    n_rdot = _div(_MOMENT, _div(_ANG, (0, 0, 1)))
    ok = n_rdot == need
    return {"verdict": CORRECT if ok else MISPRINT,
            "details": {"m33_needs": need, "N_rdot_has": n_rdot,
                        "Z_wdot_has": need,
                        "m33_taken": "m - Z_wdot = 185 + 80 = 265 kg "
                                    "(assumes Z_wdot = Y_vdot)"}}


#: Section 5 parameter list: (printed name, role, printed dims, meaning).
PARAMETER_LIST = [
    ("m", "mass", _KG, "kg"),
    ("I_z", "inertia", _KGM2, "kgm^2"),
    ("X_u (= X_udot)", ("added", _FORCE, _VEL), _KG, "kg"),
    ("Y_v (= Y_vdot)", ("added", _FORCE, _VEL), _KG, "kg"),
    ("N_r (= N_rdot)", ("added", _MOMENT, _ANG), _KG, "kg"),
    ("X_u", ("lin", _FORCE, _VEL), (1, 0, -1), "kg/s"),
    ("X_u|u|", ("quad", _FORCE, _VEL), (1, 0, -1), "kg/s"),
    ("Y_v", ("lin", _FORCE, _VEL), (1, -1, 0), "kg/m"),
    ("Y_v|v|", ("quad", _FORCE, _VEL), (1, -1, 0), "kg/m"),
    ("Z_w", ("lin", _FORCE, _VEL), (1, 0, -1), "kg/s"),
    ("Z_w|w|", ("quad", _FORCE, _VEL), (1, 0, -1), "kg/s"),
    ("N_r", ("lin", _MOMENT, _ANG), (1, 2, -1), "kgm^2/s"),
    ("N_r|r|", ("quad", _MOMENT, _ANG), _KGM2, "kgm^2"),
    ("M_q", ("lin", _MOMENT, _ANG), (1, 2, -1), "kgm^2/s"),
    ("M_q|q|", ("quad", _MOMENT, _ANG), _KGM2, "kgm^2"),
]


def _unit_str(d):
    m, l, tt = d
    num = "kg" + ("" if l <= 0 else ("m" if l == 1 else f"m^{l}"))
    den = []
    if l < 0:
        den.append("m" if l == -1 else f"m^{-l}")
    if tt < 0:
        den.append("s" if tt == -1 else f"s^{-tt}")
    return num + ("/" + "".join(den) if den else "")


def check_units():
    """Units of the Section 5 parameter list, by dimensional analysis."""
    wrong = []
    for name, role, dims, printed in PARAMETER_LIST:
        if isinstance(role, tuple):
            kind, gen, vel = role
            if kind == "added":
                need = _div(gen, _div(vel, (0, 0, 1)))
            else:
                need = _div(gen, vel, 1 if kind == "lin" else 2)
        else:
            need = dims
        if need != dims:
            wrong.append((name, printed, _unit_str(need)))
    return {"verdict": MISPRINT if wrong else CORRECT,
            "details": {"wrong_units (name, printed, needed)": wrong,
                        "names": "added-mass terms printed as X_u, Y_v, N_r "
                                 "(for X_udot, Y_vdot, N_rdot)"}}


def check_reference():
    """Section 5 pieces: printed vs corrected continuity and points a-f."""
    pts = switch_points()
    out = {}
    for variant in ("printed", "corrected"):
        pieces = trajectory_pieces(variant)
        jumps, speeds = [], []
        for (t0, t1, p), (_, _, nxt) in zip(pieces[:-1], pieces[1:]):
            a = np.array([float(c.subs(t, t1)) for c in p])
            b = np.array([float(c.subs(t, t1)) for c in nxt])
            jumps.append((t1, float(np.linalg.norm(b - a))))
        for t0, t1, p in pieces:
            v = [float(sp.diff(c, t).subs(t, (t0 + t1) / 2)) for c in p]
            speeds.append((t0, t1, float(np.linalg.norm(v))))
        starts = []
        for (t0, _, p), key in zip(pieces[1:], "abcdef"):
            a = np.array([float(c.subs(t, t0)) for c in p])
            starts.append((key, float(np.linalg.norm(
                a - np.array(pts[key], dtype=float)))))
        out[variant] = {"jumps": jumps, "speeds": speeds,
                        "start_vs_point": starts}
    # heading jump of psi_d at each switch (one-sided jets, corrected)
    heads = []
    for t0 in (1000, 1050, 1200, 1250, 1400, 1450):
        before, after = jet_at(t0 - 1e-9), jet_at(float(t0))
        d = (np.arctan2(after["y_d1"], after["x_d1"])
             - np.arctan2(before["y_d1"], before["x_d1"]))
        heads.append((t0, float(np.rad2deg((d + np.pi) % (2 * np.pi)
                                           - np.pi))))
    out["psi_d_jump_deg"] = heads
    spiral_end = out["corrected"]["jumps"][0][1]
    cor_ok = (all(j < 1e-9 for _, j in out["corrected"]["jumps"][1:])
              and all(d < 1e-9 for _, d in out["corrected"]["start_vs_point"])
              and all(abs(v - 1) < 1e-9
                      for _, _, v in out["corrected"]["speeds"][1:]))
    printed_bad = (any(j > 1e-9 for _, j in out["printed"]["jumps"][1:])
                   or any(d > 1e-9
                          for _, d in out["printed"]["start_vs_point"]))
    verdict = MISPRINT if (cor_ok and printed_bad) else (
        CORRECT if not printed_bad else SUBSTANTIVE)
    out["spiral_end_to_a"] = spiral_end
    return {"verdict": verdict, "details": out}


def check_eq15(n=200, seed=12):
    """Eq. (15): derived V1' has ``-v_p sin(e_theta)``, printed ``sin(theta)``."""
    ly = lyapunov()
    pts = random_points(n, seed)
    d = evaluate(ly["Vdot"][1], pts)
    e_c = max_rel_error(d, evaluate(ly["expected"]["eq15"], pts))
    e_p = max_rel_error(d, evaluate(ly["printed"]["eq15"], pts))
    verdict = printed_vs_derived(e_c, e_p)
    return {"verdict": verdict,
            "details": {"max_rel_err_corrected": e_c,
                        "max_rel_err_printed": e_p}}


def check_eq19(n=200, seed=13):
    """Eq. (17) into Eq. (15) gives Eq. (19)."""
    ly = lyapunov()
    pts = random_points(n, seed)
    err = max_rel_error(evaluate(ly["Vdot"][1], pts),
                        evaluate(ly["expected"]["eq19"], pts))
    return {"verdict": CORRECT if err < TOL else SUBSTANTIVE,
            "details": {"max_rel_err": err}}


def check_eq25(n=200, seed=14):
    """Eq. (22)-(25) with delta_1, delta_2 (omega_v = omega_w = 0)."""
    s = symbols()
    ly = lyapunov()
    ev = error_variables()
    ref = reference_quantities()
    pts = random_points(n, seed, omega_v=0.0, omega_w=0.0)
    err25 = max_rel_error(evaluate(ly["Vdot"][2], pts),
                          evaluate(ly["expected"]["eq25"], pts))
    plant = plant_rhs()
    ea_dot = total_derivative(ev["e_alpha"], plant)
    eq22a = (ref["v_t_dot"] * sp.sin(ev["e_psi"])
             + ref["v_t"] * sp.cos(ev["e_psi"])
             * (s.r / sp.cos(s.theta) - ref["psi_d_dot"])
             - total_derivative(ev["alpha_d"], plant))
    eb_dot = total_derivative(ev["e_beta"], plant)
    eq22b = (ref["v_p_dot"] * sp.sin(ev["e_theta"])
             + ref["v_p"] * sp.cos(ev["e_theta"]) * (s.q - ref["theta_d_dot"])
             - total_derivative(ev["beta_d"], plant))
    err22 = max(max_rel_error(evaluate(ea_dot, pts), evaluate(eq22a, pts)),
                max_rel_error(evaluate(eb_dot, pts), evaluate(eq22b, pts)))
    ok = err25 < TOL and err22 < TOL
    return {"verdict": CORRECT if ok else SUBSTANTIVE,
            "details": {"max_rel_err_eq25": err25, "max_rel_err_eq22": err22}}


def check_eq47():
    """Appendix Eq. (47) is singular at cos(e_psi) = 0 and cos(e_theta) = 0."""
    ev = error_variables()
    xu = xu_virtual_controls()
    out = {}
    for deg in (89.0, 89.9, 89.99, 90.0):
        p = on_track_point(1.0, e_psi=np.deg2rad(deg), r=0.05, v=0.1)
        out[f"r_d_xu(e_psi={deg})"] = float(evaluate(xu["r_d"], p)[0])
        out[f"r_d_bio(e_psi={deg})"] = float(evaluate(ev["r_d"], p)[0])
    # numerator of Eq. (47) r_d at exactly 90 deg: nonzero => pole
    p90 = on_track_point(1.0, e_psi=np.pi / 2, r=0.05, v=0.1)
    num_r = float(evaluate(ev["num_r"], p90)[0])
    # pitch: a 45 deg dive (z_d1 = v_t, theta_d = -45 deg) and
    # theta = theta_d + e_theta, so cos(theta) stays away from zero
    for deg in (89.0, 89.99, 90.0):
        p = on_track_point(1.0, q=0.05, w=0.1, z_d1=1.0,
                           theta=np.deg2rad(deg) - np.pi / 4)
        out[f"q_d_xu(e_theta={deg})"] = float(evaluate(xu["q_d"], p)[0])
        out[f"q_d_bio(e_theta={deg})"] = float(evaluate(ev["q_d"], p)[0])
    num_q = float(evaluate(ev["num_q"], p)[0])
    grow_r = abs(out["r_d_xu(e_psi=89.99)"]) > 50 * abs(
        out["r_d_xu(e_psi=89.0)"])
    grow_q = abs(out["q_d_xu(e_theta=89.99)"]) > 20 * abs(
        out["q_d_xu(e_theta=89.0)"])
    bio_finite = (np.isfinite(out["r_d_bio(e_psi=90.0)"])
                  and np.isfinite(out["q_d_bio(e_theta=90.0)"]))
    singular = grow_r and grow_q and abs(num_r) > 1e-6 and abs(num_q) > 1e-6
    out["numerator_r_at_90deg"] = num_r
    out["numerator_q_at_90deg"] = num_q
    return {"verdict": CORRECT if singular and bio_finite else SUBSTANTIVE,
            "details": out}

"""Lyapunov steps: Eq. (15), (19), (22), (25), (27), (31), (34), (38), (42)."""
import numpy as np
import sympy as sp

from derivation.symbolic import (
    control_law,
    error_dynamics,
    error_variables,
    lyapunov,
    reference_quantities,
    regulator_rhs,
    symbols,
)
from derivation.symbolic.checks_proof import closed_loop_sample
from derivation.symbolic.closed_loop import estimation_errors
from derivation.symbolic.controller import cross_terms
from derivation.symbolic.lyapunov import eq27_form, eq40_printed, eq43_z
from derivation.symbolic.numeric import (
    compile_expr,
    evaluate,
    max_rel_error,
    on_track_point,
    random_points,
    solve_tau,
)

TOL = 1e-9


def _res(variant, k, form, p, printed=False, mismatch=True):
    ly = lyapunov(variant)
    d = ly["Vdot"][k] - (ly["mismatch"][k] if mismatch else 0)
    exp = (ly["printed"] if printed else ly["expected"])[form]
    return max_rel_error(evaluate(d, p), evaluate(exp, p))


def test_eq15_corrected_not_printed():
    p = random_points(300, seed=31)
    assert _res("corrected", 1, "eq15", p) < TOL
    assert _res("corrected", 1, "eq15", p, printed=True) > 1e-3
    ly = lyapunov()
    s = symbols()
    ev = error_variables()
    diff = ly["printed"]["eq15"] - ly["expected"]["eq15"]
    v_p = reference_quantities()["v_p"]
    assert sp.simplify(diff - ev["e_z"] * v_p
                       * (sp.sin(ev["e_theta"]) - sp.sin(s.theta))) == 0


def test_eq19_with_eq17():
    p = random_points(300, seed=32)
    assert _res("corrected", 1, "eq19", p) < TOL


def test_eq25_with_delta_and_mismatch():
    p = random_points(300, seed=33)
    assert _res("corrected", 2, "eq25", p) < TOL
    # without the omega_v, omega_w mismatch terms it holds only if they vanish
    assert _res("corrected", 2, "eq25", p, mismatch=False) > 1e-3
    p0 = random_points(300, seed=33, omega_v=0.0, omega_w=0.0)
    assert _res("corrected", 2, "eq25", p0, mismatch=False) < TOL


def test_eq22_rows_in_eq35():
    """Eq. (22) + Eq. (23): e_alpha', e_beta' rows with delta_1, delta_2."""
    dyn = error_dynamics()
    p = random_points(300, seed=34)
    raw, der = evaluate(dyn["raw"], p), evaluate(dyn["derived"], p)
    assert max_rel_error(raw[3], der[3]) < TOL
    assert max_rel_error(raw[4], der[4]) < TOL


def test_eq27_pairing():
    ly = lyapunov()
    raw = error_dynamics()["raw"]
    form = eq27_form(raw[5], raw[6], raw[7])
    p = random_points(300, seed=35)
    d = evaluate(ly["Vdot"][3] - ly["mismatch"][2], p)
    assert max_rel_error(d, evaluate(form, p)) < TOL
    # the swapped pairing (what Eq. 29 as printed cancels) is not Eq. 27
    ev = error_variables()
    xq, xr = cross_terms()
    swapped = form + ev["e_r"] * (xq - xr) + ev["e_q"] * (xr - xq)
    assert max_rel_error(d, evaluate(swapped, p)) > 1e-3


def test_eq31_corrected_law_with_1_over_m():
    p = closed_loop_sample("corrected", 300, seed=36)
    assert _res("corrected", 3, "eq31", p) < TOL
    assert _res("corrected", 3, "eq31", p, printed=True) > 1e-3
    # exact (no mismatch) when what = omega and omega_v = omega_w = 0
    pi = closed_loop_sample("corrected", 300, seed=36, ideal=True)
    assert _res("corrected", 3, "eq31", pi, mismatch=False) < TOL


def test_eq27_closed_loop_equals_eq31():
    p = closed_loop_sample("corrected", 200, seed=41)
    assert _res("corrected", 3, "eq27", p) < TOL
    ly = lyapunov()
    assert max_rel_error(evaluate(ly["expected"]["eq27"], p),
                         evaluate(ly["expected"]["eq31"], p)) < TOL


def test_eq28_shunting_form_and_bounds():
    """Eq. (28) second line; with B = D: S' = -(A + |e|) S + B e; the output
    cannot leave [-D, B]."""
    s = symbols()
    e = sp.Symbol("e_i", real=True)
    S_dot = regulator_rhs(e, e, e)[s.S_u]
    f, g = sp.Max(e, 0), sp.Max(-e, 0)
    second = -(s.A_u + f + g) * s.S_u + (s.B_u * f - s.D_u * g)
    p = random_points(300, seed=42)
    p["e_i"] = np.random.default_rng(42).uniform(-3, 3, 300)
    fn = sp.lambdify([e, s.S_u, s.A_u, s.B_u, s.D_u], [S_dot, second,
                     S_dot.subs(s.D_u, s.B_u)
                     - (-(s.A_u + sp.Abs(e)) * s.S_u + s.B_u * e)])
    a, b, c = fn(p["e_i"], p["S_u"], p["A_u"], p["B_u"], p["D_u"])
    assert max_rel_error(a, b) < TOL
    assert np.max(np.abs(c)) < 1e-12
    at_top = fn(p["e_i"], p["B_u"], p["A_u"], p["B_u"], p["D_u"])[0]
    at_bottom = fn(p["e_i"], -p["D_u"], p["A_u"], p["B_u"], p["D_u"])[0]
    assert np.all(at_top <= 0) and np.all(at_bottom >= 0)


def test_eq31_fails_with_printed_law():
    p = closed_loop_sample("printed", 200, seed=37)
    assert _res("printed", 3, "eq31", p) > 1e-3


def test_eq34_any_B_D_and_eq38_with_B_eq_D():
    p = closed_loop_sample("corrected", 300, seed=38, b_eq_d=False)
    assert _res("corrected", 4, "eq34", p) < TOL
    assert _res("corrected", 4, "eq38", p) > 1e-3       # needs B = D
    pe = closed_loop_sample("corrected", 300, seed=38)
    assert _res("corrected", 4, "eq38", pe) < TOL


def test_v5dot_implementable_estimator():
    """what' = e/c, weights c/(2 m): V5' = negative part + delta (+ leak)."""
    p = closed_loop_sample("corrected", 300, seed=39)
    assert _res("corrected", 5, "V5dot", p) < TOL
    assert _res("corrected", 5, "eq42", p) < TOL         # sigma = 0
    assert _res("corrected", 5, "eq42", p, printed=True) > 1e-3
    pl = closed_loop_sample("corrected", 300, seed=39, sigma_zero=False)
    assert _res("corrected", 5, "V5dot", pl) < TOL
    assert _res("corrected", 5, "eq42", pl) > 1e-3       # leakage term


def test_eq42_follows_from_unimplementable_eq41_only():
    s = symbols()
    ly = lyapunov()
    ev = error_variables()
    wt = estimation_errors()
    c = (s.c_u, s.c_q, s.c_r)
    E = (ev["e_u"], ev["e_q"], ev["e_r"])
    eq41 = [-w - e / ci for w, e, ci in zip(wt, E, c)]
    assert sp.expand(eq40_printed(eq41) - ly["printed"]["eq42"]) == 0
    # implementable law: wt' = -what' = -e/c
    impl = [-e / ci for e, ci in zip(E, c)]
    d = sp.expand(eq40_printed(impl) - ly["printed"]["eq42"]
                  - sum(ci * w**2 for ci, w in zip(c, wt)))
    assert d == 0


def test_eq43_eq44_counterexample():
    ly = lyapunov()
    law = control_law()
    p = on_track_point(1.0, u=1.5, q=0.3, r=-0.2)
    p = solve_tau(compile_expr(law["G"]), compile_expr(law["F"]), p)
    V5 = evaluate(ly["V"][5], p)[0]
    V5dot = evaluate(ly["Vdot"][5], p)[0]
    z = eq43_z()
    assert V5 > 0.1 and abs(V5dot) < 1e-12
    assert evaluate((z.T * z)[0], p)[0] < 1e-24
    # Eq. (43) 2 V5' = |z|^2 is false at random points
    pr = random_points(200, seed=40)
    assert max_rel_error(2 * evaluate(ly["printed"]["eq42"], pr),
                         evaluate((z.T * z)[0], pr)) > 1e-3
    assert np.all(np.isfinite(evaluate(ly["V5_printed"], pr)))

"""Implicit control law, decoupling matrix G, det(I - G), closed loop."""
import numpy as np
import pytest
import sympy as sp

from derivation.symbolic import (
    control_law,
    decoupling_closed_form,
    error_dynamics,
    error_variables,
    printed_eq35,
    symbols,
    xu_virtual_controls,
)
from derivation.symbolic.checks_proof import closed_loop_sample
from derivation.symbolic.numeric import (
    compile_expr,
    evaluate,
    max_rel_error,
    on_track_point,
    random_points,
)
from derivation.symbolic.reference import jet_at
from derivation.symbolic.symbols import paper_values

TOL = 1e-9


def _tau_free(expr):
    return not (set(symbols().tau) & expr.free_symbols)


def test_ud_alphad_betad_dot_do_not_depend_on_tau():
    law = control_law()
    ev = error_variables()
    assert _tau_free(law["u_d_dot"])
    assert _tau_free(ev["alpha_d_dot"]) and _tau_free(ev["beta_d_dot"])
    assert not _tau_free(law["q_d_dot"]) and not _tau_free(law["r_d_dot"])


@pytest.mark.parametrize("variant", ["corrected", "printed", "xu"])
def test_law_is_affine_in_tau(variant):
    s = symbols()
    law = control_law(variant)
    # G has no tau: Phi is affine
    assert all(_tau_free(g) for g in law["G"])
    pts = random_points(200, seed=4, angle_error_max=1.2)
    tau = sp.Matrix(s.tau)
    lhs = evaluate(law["Phi"], pts)
    rhs = evaluate(law["F"] + law["G"] * tau, pts)
    assert max_rel_error(lhs, rhs) < TOL


@pytest.mark.parametrize("variant", ["corrected", "xu"])
def test_G_structure_and_closed_form(variant):
    G = control_law(variant)["G"]
    assert all(g == 0 for g in G[0, :])          # u_d' has no tau
    assert G[2, 1] == 0                           # r_d has no q
    assert G[1, 2] != 0                           # q_d does contain r
    pts = random_points(300, seed=5, angle_error_max=1.2)
    assert max_rel_error(compile_expr(G)(pts),
                         compile_expr(decoupling_closed_form(variant))(pts)) \
        < TOL


def test_det_factorizes():
    law = control_law()
    G = law["G"]
    pts = random_points(300, seed=6)
    det = evaluate(law["det"], pts)
    num = np.linalg.det(np.moveaxis(evaluate(sp.eye(3) - G, pts), -1, 0))
    assert max_rel_error(det, num) < TOL
    fac = evaluate((1 - G[1, 1]) * (1 - G[2, 2]), pts)
    assert max_rel_error(det, fac) < TOL
    # G_qr * G_rq = 0 because G_rq = 0, not G_qr
    assert np.max(np.abs(evaluate(G[1, 2], pts))) > 1e-3


def test_solved_tau_is_a_fixed_point():
    law = control_law()
    p = closed_loop_sample("corrected", 200, seed=7)
    s = symbols()
    tau = np.array([p[str(k)] for k in s.tau])
    assert max_rel_error(evaluate(law["Phi"], p)[:, 0], tau) < TOL
    sol = evaluate(law["tau"], p)[:, 0]        # Cramer's rule expression
    assert max_rel_error(sol, tau) < TOL


def test_det_on_track_vanishes_at_m22_over_m11_vt():
    """Straight level track, 1 m/s, zero errors, v = w = q = r = 0."""
    det = compile_expr(control_law()["det"])
    m11, m22, m33 = 215.0, 265.0, 265.0
    us = np.linspace(0.2, 2.0, 37)
    got = det(on_track_point(1.0, u=us, n=us.size))
    want = (1 - m11 * us / m33) * (1 - m11 * us / m22)
    assert max_rel_error(got, want) < TOL
    u_star = m22 / m11
    assert abs(det(on_track_point(1.0, u=u_star))[0]) < 1e-14
    d1 = det(on_track_point(1.0))[0]
    assert d1 == pytest.approx((1 - m11 / m22) ** 2, rel=1e-12)
    assert d1 == pytest.approx(0.0356, abs=5e-5)
    # other headings and speeds: still (1 - m11 u / (m v_t))^2 form
    for heading in (0.3, 2.0, -2.5):
        d = det(on_track_point(2.0, heading=heading, u=2.0))[0]
        assert d == pytest.approx((1 - m11 / m22) ** 2, rel=1e-12)


@pytest.mark.parametrize("e_psi", [np.pi / 2, -np.pi / 2])
def test_det_negative_after_corner(e_psi):
    det = compile_expr(control_law()["det"])
    d = det(on_track_point(1.0, e_psi=e_psi))[0]
    m11, m22 = 215.0, 265.0
    assert d < 0
    assert d == pytest.approx((1 - m11 / m22 - 1) * (1 - m11 / m22), rel=1e-12)


def test_eq47_singular_where_eq23_is_not():
    xu = xu_virtual_controls()
    ev = error_variables()
    vals = []
    for eps in (1e-2, 1e-4, 1e-6):
        p = on_track_point(1.0, e_psi=np.pi / 2 - eps, r=0.05, v=0.1)
        vals.append((evaluate(xu["r_d"], p)[0], evaluate(ev["r_d"], p)[0]))
    (x1, b1), (x2, b2), (x3, b3) = vals
    assert abs(x2 / x1) == pytest.approx(100, rel=1e-2)   # ~ 1/cos(e_psi)
    assert abs(x3 / x2) == pytest.approx(100, rel=1e-2)
    assert abs(b3 - b1) < 1e-3                             # Eq. (23) finite
    for eps in (1e-2, 1e-5):
        p = on_track_point(1.0, q=0.05, w=0.1, z_d1=1.0,
                           theta=np.pi / 2 - eps - np.pi / 4)
        vals.append(evaluate(xu["q_d"], p)[0])
    assert abs(vals[-1] / vals[-2]) == pytest.approx(1000, rel=1e-2)


@pytest.mark.parametrize("variant,regulator", [("corrected", "bio"),
                                               ("printed", "bio"),
                                               ("xu", "bio"),
                                               ("corrected", "linear")])
def test_closed_loop_error_dynamics(variant, regulator):
    dyn = error_dynamics(variant, regulator)
    p = closed_loop_sample(variant, 200, seed=8, regulator=regulator,
                           angle_error_max=1.2)
    raw = evaluate(dyn["raw"], p)
    assert max_rel_error(raw, evaluate(dyn["derived"], p)) < TOL
    # mismatch is real in general ...
    assert np.max(np.abs(evaluate(dyn["mismatch"], p))) > 1e-3
    # ... and vanishes with what = omega, omega_v = omega_w = 0
    pi = closed_loop_sample(variant, 200, seed=8, ideal=True,
                            regulator=regulator, angle_error_max=1.2)
    assert max_rel_error(evaluate(dyn["raw"], pi),
                         evaluate(dyn["corrected"], pi)) < TOL


def test_printed_eq35_differs_where_expected():
    dyn = error_dynamics()
    p = closed_loop_sample("corrected", 200, seed=9)
    pr = evaluate(printed_eq35(), p)
    co = evaluate(dyn["corrected"], p)
    diffs = [max_rel_error(pr[i], co[i]) for i in range(8)]
    assert all(d < TOL for d in diffs[:4])
    assert all(d > 1e-3 for d in diffs[4:])
    # the printed rows 7-8 are the closed loop of the printed law (m_ii = 1)
    dp = error_dynamics("printed")
    p1 = dict(p)
    for k in ("m11", "m55", "m66"):
        p1[k] = np.ones_like(p[k])
    pr1, cp1 = evaluate(printed_eq35(), p1), evaluate(dp["corrected"], p1)
    assert max_rel_error(pr1[6:], cp1[6:]) < TOL


def test_initial_demand():
    """docs/law.md §5: from the paper's initial state q_d, r_d ~ 10 rad/s, tau_u ~
    -2100 N (exact law, paper numbers)."""
    law = control_law()
    p = {k: np.array([v]) for k, v in paper_values().items()}
    p.update({k: np.array([v]) for k, v in jet_at(0.0).items()})
    p.update(x=np.array([10.0]), y=np.array([90.0]), z=np.array([10.0]))
    q_d = evaluate(law["q_d"], p)[0]
    r_d = evaluate(law["r_d"], p)[0]
    tau = evaluate(law["tau"], p)[:, 0]
    assert 9 < q_d < 11 and 9 < r_d < 11
    assert -2300 < tau[0] < -1900
    assert evaluate(law["det"], p)[0] > 0

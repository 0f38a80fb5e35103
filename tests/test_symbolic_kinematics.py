"""Symbols, reference quantities, total derivative, Eq. (1), (3), (5), (8)."""
import numpy as np
import pytest
import sympy as sp

from derivation.symbolic import (
    controller_model_rhs,
    error_variables,
    plant_rhs,
    reference_quantities,
    symbols,
    total_derivative,
)
from derivation.symbolic.model import (
    body_rates,
    printed_J,
    rotation,
    total_derivative_via_functions,
)
from derivation.symbolic.numeric import evaluate, max_rel_error, random_points
from derivation.symbolic.reference import jet_at, printed_eq5_psi_d
from derivation.symbolic.tracking_errors import eq8_derived, eq8_expected

TOL = 1e-9
NAMES = ("x y z theta psi u v w q r S_u S_q S_r what_u what_q what_r "
         "x_d y_d z_d x_d1 y_d1 z_d1 x_d2 y_d2 z_d2 x_d3 y_d3 z_d3 "
         "omega_u omega_v omega_w omega_q omega_r m11 m22 m33 m55 m66 X_u "
         "X_uu Y_v Y_vv Z_w Z_ww M_q M_qq N_r N_rr W_GM k1 k2 k3 k4 k5 c_u "
         "c_q c_r A_u A_q A_r B_u B_q B_r D_u D_q D_r sigma_u sigma_q "
         "sigma_r tau_u tau_q tau_r").split()


def test_symbols_names_and_realness():
    s = symbols()
    for name in NAMES:
        sym = getattr(s, name)
        assert isinstance(sym, sp.Symbol) and sym.name == name
        assert sym.is_real
    assert s.all["x_d2"] is s.x_d2


def test_reference_closed_forms_match_raw_derivatives():
    s = symbols()
    ref = reference_quantities()
    for base, dot in (("psi_d", "psi_d_dot"), ("theta_d", "theta_d_dot"),
                      ("v_t", "v_t_dot"), ("v_p", "v_p_dot")):
        raw = total_derivative(ref[base], {})
        assert sp.simplify(raw - ref[dot]) == 0, base
    # psi_d is atan2: correct quadrant
    assert float(ref["psi_d"].subs({s.x_d1: -1, s.y_d1: 0})) == pytest.approx(
        np.pi)
    assert float(printed_eq5_psi_d().subs({s.x_d1: -1, s.y_d1: 1e-30})) \
        == pytest.approx(0.0, abs=1e-12)


def test_total_derivative_raises_beyond_jet_and_without_rhs():
    s = symbols()
    with pytest.raises(ValueError):
        total_derivative(s.x_d3 * s.u, {s.u: 1})
    with pytest.raises(ValueError):
        total_derivative(s.u * s.v, {s.u: 1})
    # jet chain: d/dt x_d2 = x_d3
    assert total_derivative(s.x_d2**2, {}) == 2 * s.x_d2 * s.x_d3


def test_total_derivative_equals_functions_of_t():
    ev = error_variables()
    model = controller_model_rhs()
    pts = random_points(200, seed=1)
    for key in ("u_d", "e_alpha", "beta_d"):
        a = total_derivative(ev[key], model)
        b = total_derivative_via_functions(ev[key], model)
        assert max_rel_error(evaluate(a, pts), evaluate(b, pts)) < TOL, key


def test_eq1_printed_J_is_R_transpose():
    J, R = printed_J(), rotation()
    assert all(sp.simplify(x) == 0 for x in J - R.T)
    assert not all(sp.simplify(x) == 0 for x in J - R)


def test_eq3_and_body_roll_rate():
    s = symbols()
    rhs = plant_rhs()
    R = rotation()
    pdot = R * sp.Matrix([s.u, s.v, s.w])
    assert all(sp.simplify(rhs[k] - pdot[i]) == 0
               for i, k in enumerate((s.x, s.y, s.z)))
    Rdot = total_derivative(R, {s.theta: rhs[s.theta], s.psi: rhs[s.psi]})
    w = body_rates()
    skew = sp.Matrix([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    assert all(sp.simplify(x) == 0 for x in R.T * Rdot - skew)
    assert sp.simplify(w[0] + s.r * sp.tan(s.theta)) == 0


def test_e_is_sqrt_of_one_plus_body_errors():
    ev = error_variables()
    e_body = sp.sqrt(1 + ev["e_x"]**2 + ev["e_y"]**2 + ev["e_z"]**2)
    assert sp.simplify(e_body**2 - ev["e"]**2) == 0


def test_eq8_derived_equals_printed_with_reference_speeds():
    pts = random_points(300, seed=2)
    der = evaluate(eq8_derived(), pts)
    assert max_rel_error(der, evaluate(eq8_expected("reference"), pts)) < TOL
    # literal no-dot speeds are wrong
    assert max_rel_error(der, evaluate(eq8_expected("printed"), pts)) > 1e-3


def _rotating_frame_rates(roll_rate):
    s = symbols()
    ev = error_variables()
    e = sp.Matrix([ev["e_x"], ev["e_y"], ev["e_z"]])
    om = sp.Matrix([roll_rate, s.q, s.r])
    pd1 = sp.Matrix(s.jet[1])
    return e.cross(om) + sp.Matrix([s.u, s.v, s.w]) - rotation().T * pd1


def test_eq8_r_tan_theta_terms_come_from_roll_rate():
    """e' = e x omega_b + nu - R^T p_d' with omega_b = (-r tan(theta), q, r).

    With the roll rate the rows are Eq. (8); without it exactly the
    ``-e_z r tan(theta)`` and ``e_y r tan(theta)`` terms are missing.
    """
    s = symbols()
    ev = error_variables()
    pts = random_points(200, seed=3)
    expected = evaluate(eq8_expected()[:3, 0], pts)
    with_roll = evaluate(_rotating_frame_rates(body_rates()[0]), pts)
    assert max_rel_error(with_roll, expected) < TOL
    no_roll = evaluate(_rotating_frame_rates(0), pts)
    tan_terms = sp.Matrix([0, -ev["e_z"] * s.r * sp.tan(s.theta),
                           ev["e_y"] * s.r * sp.tan(s.theta)])
    assert max_rel_error(no_roll, expected) > 1e-3
    assert max_rel_error(no_roll + evaluate(tan_terms, pts), expected) < TOL


def test_jet_at_corner_is_one_sided():
    j = jet_at(1050.0)
    assert (j["x_d1"], j["y_d1"]) == (0.0, 1.0)
    j = jet_at(0.0)
    assert j["x_d1"] == pytest.approx(1.0) and j["z_d1"] == pytest.approx(0.1)

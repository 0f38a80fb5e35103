"""The builder options derived in SymPy (docs/law.md §9, docs/default_scenario.md §3).

Each option of the CasADi builder has a SymPy twin in ``derivation.symbolic``;
these tests hold the twins against their defining equations, independently
of CasADi (``tests/test_crosscheck.py`` then holds CasADi against them).
"""
import itertools

import numpy as np
import pytest
import sympy as sp

from derivation.symbolic import Design, control_law, symbols
from derivation.symbolic.closed_loop import applied_inputs, simulation_rhs
from derivation.symbolic.controller import (
    command_filter_rhs,
    cross_terms,
    regulator_terms,
    virtual_controls,
)
from derivation.symbolic.model import (
    controller_model_rhs,
    estimator_rhs,
    plant_rhs,
    total_derivative,
    total_derivative_via_functions,
)
from derivation.symbolic.numeric import (
    compile_expr,
    evaluate,
    max_rel_error,
    random_points,
    solve_tau,
)
from derivation.symbolic.reference import reference_quantities
from derivation.symbolic.tracking_errors import (
    error_variables,
    smooth_limit,
    xu_virtual_controls,
)

TOL = 1e-9
PITCH = np.radians(80)
#: The Step-1 options: (position_lyapunov, feedforward, velocity_limit).
STEP1 = list(itertools.product(("quadratic", "sqrt"), (True, False), (False, True)))


def _ideal(p):
    """what = omega, omega_v = omega_w = 0: the controller's model is the plant's."""
    for c in "uqr":
        p[f"what_{c}"] = p[f"omega_{c}"].copy()
    p["omega_v"] = np.zeros_like(p["u"])
    p["omega_w"] = np.zeros_like(p["u"])
    return p


def test_chain_rule_derivative_equals_partial_and_functions_of_t():
    model = controller_model_rhs()
    ev = error_variables("sqrt", False, True)
    p = random_points(100, seed=40, pitch_max=PITCH)
    for key in ("alpha_d", "beta_d", "e_alpha", "u_d"):
        chain = evaluate(total_derivative(ev[key], model), p)
        partial = evaluate(total_derivative(ev[key], model, method="partial"), p)
        assert max_rel_error(chain, partial) < TOL, key
    for key in ("alpha_d",):  # through the smooth limit
        chain = evaluate(total_derivative(ev[key], model), p)
        via_t = evaluate(total_derivative_via_functions(ev[key], model), p)
        assert max_rel_error(chain, via_t) < TOL, key
    # a second derivative (q_d contains beta_d'); through the limit it is held
    # against CasADi's AD in tests/test_crosscheck.py (partial diffs take seconds there)
    paper = error_variables()
    for key in ("q_d", "r_d"):
        chain = evaluate(total_derivative(paper[key], model), p)
        partial = evaluate(total_derivative(paper[key], model, method="partial"), p)
        assert max_rel_error(chain, partial) < TOL, key


def test_paper_design_is_unchanged_by_the_options_machinery():
    s = symbols()
    ev = error_variables()
    assert ev["coupling"] == (ev["e_x"], ev["e_y"], ev["e_z"])
    assert ev["alpha_d"] == -s.k2 * ev["e_y"] / ev["e"] - s.v
    assert control_law("corrected")["tau"] == control_law(Design())["tau"]


def test_normalised_coupling_is_the_gradient_of_sqrt_v1():
    """V1 = sqrt(1 + |p_e|^2) - 1 gives c_i = e_i / e, bounded by 1 (D2)."""
    ev = error_variables("sqrt")
    p = random_points(200, seed=41, pitch_max=PITCH)
    for c, e_i in zip(ev["coupling"], (ev["e_x"], ev["e_y"], ev["e_z"])):
        assert max_rel_error(evaluate(c, p), evaluate(e_i / ev["e"], p)) < TOL
    norm = evaluate(sum(c**2 for c in ev["coupling"]), p)
    assert np.all(norm < 1)
    assert max_rel_error(evaluate(ev["V1"], p), evaluate(ev["e"] - 1, p)) < TOL


@pytest.mark.parametrize("v1,feedforward", [(v, f) for v, f, lim in STEP1 if not lim])
def test_step1_for_every_position_lyapunov_function(v1, feedforward):
    """V1' along Eq. (3) = -sum k_i c_i e_i / e + c_x e_u + c_y e_alpha - c_z e_beta
    (+ c_y v + c_z w without the feed-forward): Eq. (19) for V1 = |p_e|^2/2."""
    s = symbols()
    ev = error_variables(v1, feedforward)
    c_x, c_y, c_z = ev["coupling"]
    V1_dot = total_derivative(ev["V1"], plant_rhs())
    k = (-s.k1 * ev["e_x"] * c_x - s.k2 * ev["e_y"] * c_y - s.k3 * ev["e_z"] * c_z) / ev["e"]
    expected = k + c_x * ev["e_u"] + c_y * ev["e_alpha"] - c_z * ev["e_beta"]
    if not feedforward:
        expected += c_y * s.v + c_z * s.w
    p = random_points(200, seed=42, pitch_max=PITCH)
    assert max_rel_error(evaluate(V1_dot, p), evaluate(expected, p)) < TOL


@pytest.mark.parametrize("v1,feedforward,limit", STEP1)
@pytest.mark.parametrize("xu", [False, True])
def test_step2_for_every_design(v1, feedforward, limit, xu):
    """e_alpha' = -k4 e_alpha - c_y + v_t (e_r cos e_psi + delta1) / cos theta and
    e_beta' = -k5 e_beta + c_z + v_p (e_q cos e_theta + delta2) (Eq. 25 with the
    cross terms of V1; delta = 0 for Eq. 47), along the plant with omega_v = omega_w = 0."""
    s = symbols()
    ev = error_variables(v1, feedforward, limit)
    vc = xu_virtual_controls(v1, feedforward, limit) if xu else ev
    ref = reference_quantities()
    plant = plant_rhs()
    d1 = 0 if xu else ev["delta1"]
    d2 = 0 if xu else ev["delta2"]
    rows = [
        (total_derivative(ev["e_alpha"], plant),
         -s.k4 * ev["e_alpha"] - ev["coupling"][1]
         + ref["v_t"] * (vc["e_r"] * sp.cos(ev["e_psi"]) + d1) / sp.cos(s.theta)),
        (total_derivative(ev["e_beta"], plant),
         -s.k5 * ev["e_beta"] + ev["coupling"][2]
         + ref["v_p"] * (vc["e_q"] * sp.cos(ev["e_theta"]) + d2)),
    ]
    p = random_points(100, seed=43, pitch_max=PITCH, omega_v=0.0, omega_w=0.0,
                      angle_error_max=1.0 if xu else None)
    for got, want in rows:
        assert max_rel_error(evaluate(got, p), evaluate(want, p)) < TOL


DESIGNS = [
    Design(derivatives="filtered"),
    Design(derivatives="filtered", position_lyapunov="sqrt", feedforward=False, velocity_limit=True),
    Design(derivatives="filtered", rate_error="filter_output", position_lyapunov="sqrt",
           feedforward=False, velocity_limit=True, regulator="linear"),
    Design(position_lyapunov="sqrt", feedforward=False, velocity_limit=True),
]


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: f"{d.derivatives}-{d.rate_error}-{d.position_lyapunov}")
def test_step3_closed_loop_of_every_design(design):
    """At the solved tau, with the controller's model exact, e_u' = -S_u - c_x and
    e_q' = -S_q - X_q + (q_used - d/dt of what e_q measures q against), likewise e_r:
    the cross terms of Eq. (27) are cancelled; with filtered derivatives and
    virtual rate errors the filter lag xf' - q_d' remains (D1)."""
    s = symbols()
    law = control_law(design)
    ev = error_variables(**design.error_options)
    _, q_d, r_d, e_u, e_q, e_r = virtual_controls(design)
    xq, xr = cross_terms(design)
    Su, Sq, Sr = regulator_terms(design)
    plant = {**plant_rhs(), **command_filter_rhs(q_d, r_d)}
    if design.rate_error == "virtual":
        ref_q, ref_r = total_derivative(q_d, plant), total_derivative(r_d, plant)
    else:
        ref_q, ref_r = s.xf_q_dot, s.xf_r_dot
    rows = [
        (total_derivative(e_u, plant), -Su - ev["coupling"][0]),
        (total_derivative(e_q, plant), -Sq - xq + law["q_d_dot_used"] - ref_q),
        (total_derivative(e_r, plant), -Sr - xr + law["r_d_dot_used"] - ref_r),
    ]
    p = _ideal(random_points(100, seed=44, pitch_max=PITCH))
    p = solve_tau(compile_expr(law["G"]), compile_expr(law["F"]), p)
    keep = np.abs(evaluate(law["det"], p)) > 1e-2
    for got, want in rows:
        assert max_rel_error(evaluate(got, p)[keep], evaluate(want, p)[keep]) < TOL
    if design.derivatives == "filtered":
        assert law["G"] == sp.zeros(3, 3) and law["det"] == 1   # no implicit loop (D1)


def test_smooth_limit_bounds_the_commanded_sines():
    """|alpha_d| < vmax v_t, |beta_d| < vmax v_p; the identity at vmax = inf (D4)."""
    ev = error_variables("sqrt", False, True)
    raw = error_variables("sqrt", False, False)
    ref = reference_quantities()
    p = random_points(300, seed=45, pitch_max=PITCH, virtual_velocity_max=0.5)
    assert np.all(np.abs(evaluate(ev["alpha_d"] / ref["v_t"], p)) < 0.5)
    assert np.all(np.abs(evaluate(ev["beta_d"] / ref["v_p"], p)) < 0.5)
    p = random_points(300, seed=45, pitch_max=PITCH, virtual_velocity_max=np.inf)
    model = controller_model_rhs()
    for key in ("alpha_d", "beta_d"):
        assert np.array_equal(evaluate(ev[key], p), evaluate(raw[key], p)), key
    for key in ("alpha_d_dot", "beta_d_dot", "q_d", "r_d"):  # the same up to rounding
        assert max_rel_error(evaluate(ev[key], p), evaluate(raw[key], p)) < 1e-14, key
    q_d_dot = evaluate(total_derivative(ev["q_d"], model), p)
    assert max_rel_error(q_d_dot, evaluate(total_derivative(raw["q_d"], model), p)) < 1e-13
    x, b = sp.symbols("x b", positive=True)
    assert sp.limit(smooth_limit(x, b), b, sp.oo) == x
    assert sp.diff(smooth_limit(x, b), x).subs(x, 0) == 1


def test_projection_stops_outward_integration_only():
    s = symbols()
    rhs = estimator_rhs(s.u, s.q, s.r, projected=True)
    raw = estimator_rhs(s.u, s.q, s.r)
    p = random_points(400, seed=46)
    for c, e in (("u", "u"), ("q", "q"), ("r", "r")):
        got = evaluate(rhs[s.all[f"what_{c}"]], p)
        rate = evaluate(raw[s.all[f"what_{c}"]], p)
        what, bound = p[f"what_{c}"], p[f"what_max_{c}"]
        outward = ((what >= bound) & (rate > 0)) | ((what <= -bound) & (rate < 0))
        assert outward.any() and (~outward).any()
        assert np.all(got[outward] == 0) and np.array_equal(got[~outward], rate[~outward])
        assert np.all(got[np.isinf(bound)] == rate[np.isinf(bound)])


def test_command_filter_is_a_unit_gain_second_order_lag():
    """xf'' = w^2 (x_d - xf) - 2 zeta w xf': equilibrium xf = x_d, poles of s^2 + 2 zeta w s + w^2."""
    s = symbols()
    q_d, r_d = sp.symbols("q_d r_d", real=True)
    f = command_filter_rhs(q_d, r_d)
    for x, xd, target in ((s.xf_q, s.xf_q_dot, q_d), (s.xf_r, s.xf_r_dot, r_d)):
        at_rest = {x: target, xd: 0}
        assert f[x].subs(at_rest) == 0 and sp.expand(f[xd].subs(at_rest)) == 0
        J = sp.Matrix([[sp.diff(f[a], b) for b in (x, xd)] for a in (x, xd)])
        lam = sp.Symbol("lam")
        assert sp.expand(J.charpoly(lam).as_expr()
                         - (lam**2 + 2 * s.filter_zeta * s.filter_omega * lam + s.filter_omega**2)) == 0


def test_applied_inputs_saturate_or_hold():
    """The demand (the held inputs while the hold is on, else the command), through the actuators in
    the ocean loop when they are on, within the limits (docs/environment.md §4)."""
    s = symbols()
    p = random_points(400, seed=47)
    for environment in ("still", "ocean"):
        tau = applied_inputs(environment=environment)
        for j, c in enumerate("uqr"):
            got = evaluate(tau[j], p)
            demand = np.where(p["hold"] > 0.5, p[f"tau_hold_{c}"], p[f"tau_{c}"])
            if environment == "ocean":
                demand = np.where(p["actuator_on"] > 0.5, p[f"tau_act_{c}"], demand)
            want = np.clip(demand, -p[f"tau_max_{c}"], p[f"tau_max_{c}"])
            assert np.array_equal(got, want)
            assert np.any((np.abs(p[f"tau_{c}"]) > p[f"tau_max_{c}"]) & (p["hold"] < 0.5))
    assert set(simulation_rhs(Design())) == set(s.state)
    assert set(simulation_rhs(Design(environment="ocean"))) == set(s.state)

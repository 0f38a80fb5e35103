"""Properties of the CasADi derivation: the implicit law, det(I - G), exact derivatives."""

import casadi as ca
import numpy as np
import pytest

import auvsim
from auvsim.commands import verify
from derivation import layout
from derivation.closed_loop import build_closed_loop
from derivation.controller import LawOptions, TimeDerivative
from derivation.layout import JET, STATE

RNG = np.random.default_rng(20261213)


def _functions(options=LawOptions()):
    cl = build_closed_loop(options)
    q = cl.quantities
    args = [cl.x, cl.exo, cl.p]
    f = ca.Function("f", args, [q["F"], q["G"], q["tau_cmd"], q["decoupling_det"]])
    return cl, f


def _random_points(paper_exact, n):
    """Random states near the spiral and random times."""
    for _ in range(n):
        t = RNG.uniform(0, 1600)
        x = paper_exact.initial_state()
        x[STATE.slice("position")] = paper_exact.trajectory.position([t])[0] + RNG.normal(0, 3, 3)
        x[STATE.index("theta")] = RNG.uniform(-0.6, 0.6)
        x[STATE.index("psi")] = RNG.uniform(-np.pi, np.pi)
        x[STATE.slice("velocity")] = RNG.normal(0, [0.7, 0.2, 0.2, 0.2, 0.2])
        x[STATE.slice("regulator")] = RNG.normal(0, 1, 3)
        x[STATE.slice("estimate")] = RNG.normal(0, 1, 3)
        yield t, x


@pytest.mark.parametrize("variant", ["exact_bio", "printed_bio", "xu_bio"])
def test_solved_tau_satisfies_the_implicit_law(paper_exact, variant):
    options = LawOptions(**layout.GENERATED_VARIANTS[variant])
    _, f = _functions(options)
    p = paper_exact.param_vector()
    checked = 0
    for t, x in _random_points(paper_exact, 200):
        F, G, tau, det = (np.array(v) for v in f(x, paper_exact.exo([t])[0], p))
        tau, det = tau.ravel(), det.item()
        if abs(det) < 1e-3:
            continue
        residual = F.ravel() + G @ tau - tau
        assert np.all(np.abs(residual) <= 1e-9 * np.maximum(1.0, np.abs(tau)))
        # det(I - G) = (1 - G_qq)(1 - G_rr): G_qr G_rq vanishes (docs/law.md §5), G's first row is zero
        assert det == pytest.approx((1 - G[1, 1]) * (1 - G[2, 2]), rel=1e-12, abs=1e-14)
        assert np.all(G[0] == 0)
        checked += 1
    assert checked > 150


def _on_straight_track(u, e_psi_deg=0.0):
    """A level straight track along +x at 1 m/s; the vehicle on it, heading e_psi off."""
    sc = auvsim.load_scenario("paper_exact").updated({
        "reference": {"type": "waypoints", "points": [[0.0, 0.0, 50.0], [1000.0, 0.0, 50.0]], "speed": 1.0},
        "initial": {"position": [0.0, 0.0, 50.0], "velocity": [u, 0.0, 0.0, 0.0, 0.0],
                    "attitude_deg": [0.0, e_psi_deg]},
        "disturbance": {"constant": [0.0] * 5}, "integrator": {"t_final": 10.0}})
    return auvsim.evaluate(sc, 0.0, sc.initial_state())


def test_decoupling_det_on_the_track():
    # docs/law.md §5: small but positive at 1 m/s and zero at u = (m22/m11) v_t.  On a
    # level straight track G_qq = G_rr = (m11/m22) u / v_t, so det(I - G) =
    # (1 - m11 u / (m22 v_t))^2 touches zero there without changing sign.
    det_1 = _on_straight_track(1.0)["decoupling_det"]
    assert 0.02 < det_1 < 0.06
    u_star = 265.0 / 215.0
    assert abs(_on_straight_track(u_star)["decoupling_det"]) < 1e-12
    for u in (0.5, 1.0, 1.2, u_star + 0.05, 2.0):
        out = _on_straight_track(u)
        assert out["G_qq"] == pytest.approx(215.0 / 265.0 * u, rel=1e-12)
        assert out["G_rr"] == pytest.approx(215.0 / 265.0 * u, rel=1e-12)
        assert out["decoupling_det"] == pytest.approx((1 - 215.0 / 265.0 * u) ** 2, rel=1e-10)


@pytest.mark.parametrize("e_psi", [90.0, -90.0])
def test_decoupling_det_negative_just_after_a_right_angle_corner(e_psi):
    assert _on_straight_track(1.0, e_psi)["decoupling_det"] < 0


def test_time_derivative_refuses_to_need_the_fourth_derivative():
    x = ca.SX.sym("x", 2)
    jet = ca.SX.sym("j", len(JET))
    D = TimeDerivative(x, ca.vertcat(x[1], -x[0]), jet)
    x_d2, x_d3 = jet[JET.index("x_d2")], jet[JET.index("x_d3")]
    assert ca.depends_on(D(x_d2 * x[0]), x_d3)  # p_d'' -> p_d''' is fine
    with pytest.raises(ValueError, match="p_d''''"):
        D(x_d3)


def test_virtual_control_derivatives_match_finite_differences():
    # The controller differentiates along its own model; make the model exact
    # (estimates start at the true disturbance and are frozen by a huge c, no
    # limits) and compare with fourth-order central differences.
    _, ds = verify.simulate_trajectory(verify.EXACT_MODEL_CHANGES)
    assert verify.smooth_mask(ds).mean() > 0.95
    for name, err in verify.derivative_errors(ds).items():
        assert err < 1e-6, name
        assert np.ptp(ds[name].values) > 1e-4, name  # the signal moves: the check has teeth


@pytest.mark.parametrize("rate_error", ["virtual", "filter_output"])
def test_filtered_derivatives_remove_the_implicit_law(paper_exact, rate_error):
    cl = build_closed_loop(LawOptions(derivatives="filtered", rate_error=rate_error))
    q = cl.quantities
    assert ca.SX(q["G"]).nnz() == 0  # structurally zero: no tau on the right-hand side
    f = ca.Function("f", [cl.x, cl.exo, cl.p], [q["decoupling_det"], q["e_q"], q["e_r"], q["q_d"], q["r_d"]])
    x = paper_exact.initial_state()
    x[layout.STATE_NAMES.index("xf_q")], x[layout.STATE_NAMES.index("xf_r")] = 0.3, -0.2
    det, e_q, e_r, q_d, r_d = (float(v) for v in f(x, paper_exact.exo([0.0])[0], paper_exact.param_vector()))
    assert det == 1.0
    reference_q, reference_r = (q_d, r_d) if rate_error == "virtual" else (0.3, -0.2)
    assert e_q == pytest.approx(x[layout.STATE_NAMES.index("q")] - reference_q)
    assert e_r == pytest.approx(x[layout.STATE_NAMES.index("r")] - reference_r)

"""The navigation filter's EKF (derivation/navigation.py, docs/navigation.md).

Held against: the SymPy twin of its model's Jacobians (derivation/symbolic/navigation.py) at random
points, central differences of its discrete step, and, with linear dynamics and measurements, a Kalman
filter written here in NumPy (the textbook form, P+ = (I - K H) P, not Joseph's).
"""

import math

import casadi as ca
import numpy as np
import pytest
import sympy as sp
from scipy.stats import chi2

from derivation import navigation as N
from derivation.symbolic import navigation as SN


@pytest.fixture(scope="module")
def ekf():
    return N.build_ekf(N.kinematic_model())


NX, NW, NK = len(N.NAV_STATES), len(N.NAV_NOISE), len(N.NAV_DECAY)
DECAY = np.full(NK, 1 / 300)


def _random_point(rng):
    x = rng.normal(0, 1, NX)
    x[N.NAV_STATES.index("theta")] = rng.uniform(-1.2, 1.2)  # away from +-90 deg, where psi' = r / cos(theta) is singular
    x[N.NAV_STATES.index("psi")] = rng.uniform(-math.pi, math.pi)
    return x, rng.normal(0, 0.3, 2 * len(N.NAV_INPUTS))  # the gyros at the step's start and end


def _state(**values):
    x = np.zeros(NX)
    for name, value in values.items():
        x[N.NAV_STATES.index(name)] = value
    return x


def test_the_jacobians_match_the_sympy_twin(monkeypatch):
    """derivation.crosscheck.compare_navigation (also a check of `auvsim verify`), and it fails on a wrong twin."""
    from derivation import crosscheck  # noqa: PLC0415

    r = crosscheck.compare_navigation(n=50, seed=2400)
    assert r["worst"] < 1e-13 and set(r["errors"]) >= {"f", "f_x", "f_w", "fm", "fm_x", "fm_w", "h_water_velocity"}, r
    wrong = SN.rates

    def rates():  # psi' without 1 / cos(theta): the comparison must see it
        f = wrong()
        return f.subs(sp.cos(SN.STATE[3]), 1)

    monkeypatch.setattr(SN, "rates", rates)
    assert crosscheck.compare_navigation(n=5, seed=2400)["errors"]["f_x"] > 1e-3
    monkeypatch.undo()
    wrong_model = SN.model_aided_rates

    def model_aided_rates():  # the surge force without its mass: the rates must see it
        return wrong_model().subs(SN.FORCE, SN.FORCE * SN.MODEL[0])

    monkeypatch.setattr(SN, "model_aided_rates", model_aided_rates)
    errors = crosscheck.compare_navigation(n=5, seed=2400)["errors"]
    assert errors["fm"] > 1e-3 and errors["f"] < 1e-13


def test_predict_propagates_the_covariance_through_the_steps_jacobian(ekf):
    """P' = A P A^T with A the central differences of the mean's discrete step (no process noise)."""
    rng = np.random.default_rng(np.random.SeedSequence(2401))
    x, u = _random_point(rng)
    dt = 0.05
    G = rng.normal(0, 1, (NX, NX))
    P = G @ G.T / NX + np.eye(NX) * 1e-3
    mean = lambda v: np.asarray(ekf["predict"](v, P, u, dt, np.zeros(NW), DECAY)[0]).ravel()  # noqa: E731
    eps = 1e-6
    A = np.column_stack([(mean(x + eps * e) - mean(x - eps * e)) / (2 * eps) for e in np.eye(NX)])
    _, P_next = ekf["predict"](x, P, u, dt, np.zeros(NW), DECAY)
    np.testing.assert_allclose(np.asarray(P_next), A @ P @ A.T, rtol=1e-7, atol=1e-9)


def _linear_model(rng):
    F = 0.9 * np.eye(4) + 0.05 * rng.normal(0, 1, (4, 4))  # stable: the state stays of order 1
    B = rng.normal(0, 1, (4, 1))
    L = rng.normal(0, 1, (4, 2))
    H = {"a": rng.normal(0, 1, (2, 4)), "b": rng.normal(0, 1, (1, 4))}
    fm = N.FilterModel(nx=4, nu=1, nw=2,
                       step=lambda x, u, w, dt, k: ca.mtimes(F, x) + ca.mtimes(B, u) + ca.mtimes(L, w),
                       measurements={k: ((lambda Hk: lambda x: ca.mtimes(Hk, x))(Hk), ()) for k, Hk in H.items()})
    return fm, F, B, L, H


def test_with_linear_dynamics_it_is_the_kalman_filter():
    rng = np.random.default_rng(np.random.SeedSequence(2402))
    fm, F, B, L, H = _linear_model(rng)
    ekf = N.build_ekf(fm, prefix="linear")
    dt, Qc = 0.1, np.array([0.3, 0.05])
    R = {"a": np.array([0.2, 0.4]), "b": np.array([0.1])}
    x, P = rng.normal(0, 1, 4), np.eye(4)
    xk, Pk = x.copy(), P.copy()
    for k in range(200):
        u = rng.normal(0, 1, 1)
        x, P = (np.asarray(a) for a in ekf["predict"](x, P, u, dt, Qc, np.zeros(0)))
        x = x.ravel()
        xk = F @ xk + B @ u
        Pk = F @ Pk @ F.T + L @ np.diag(Qc / dt) @ L.T
        for name in ("a", "b") if k % 3 == 0 else ("a",):
            z = H[name] @ xk + rng.normal(0, 1, H[name].shape[0])
            x, P, y, nis, accepted = (np.asarray(a) for a in ekf[f"update_{name}"](x, P, z, R[name], 1e300))
            x = x.ravel()
            S = H[name] @ Pk @ H[name].T + np.diag(R[name])
            K = Pk @ H[name].T @ np.linalg.inv(S)
            innovation = z - H[name] @ xk
            np.testing.assert_allclose(y.ravel(), innovation, rtol=1e-12, atol=1e-12)
            assert nis.item() == pytest.approx(innovation @ np.linalg.solve(S, innovation), rel=1e-12)
            assert accepted.item() == 1.0
            xk = xk + K @ innovation
            Pk = (np.eye(4) - K @ H[name]) @ Pk
        np.testing.assert_allclose(x, xk, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(P, Pk, rtol=1e-12, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(P) > 0) and np.array_equal(P, P.T)


def test_an_outlier_fix_is_gated(ekf):
    """A 50 m position fix fails the chi-square gate: the estimate and covariance stay; a fix at 1 sigma passes."""
    x = _state(x=10.0, y=20.0, z=5.0, theta=0.05, psi=0.3, u=1.0)
    P = np.diag([{"x": 1.0, "y": 1.0, "z": 0.1, "theta": 1e-4, "psi": 1e-4}.get(n, 0.01) for n in N.NAV_STATES])
    gate = chi2.ppf(0.9973, 2)
    R = np.array([0.25, 0.25])
    x_new, P_new, _, nis, accepted = ekf["update_position"](x, P, [60.0, 20.0], R, gate)
    assert float(accepted) == 0.0 and float(nis) > gate
    np.testing.assert_array_equal(np.asarray(x_new).ravel(), x)
    np.testing.assert_array_equal(np.asarray(P_new), P)
    x_new, P_new, _, nis, accepted = ekf["update_position"](x, P, [11.0, 20.0], R, gate)
    assert float(accepted) == 1.0 and float(nis) < gate
    assert 10.0 < float(x_new[0]) < 11.0 and float(P_new[0, 0]) < 1.0


def test_the_heading_innovation_is_wrapped(ekf):
    x = _state(psi=math.pi - 0.01, u=1.0)
    P = np.eye(NX) * 1e-2
    _, _, y, _, _ = ekf["update_attitude"](x, P, [0.0, -math.pi + 0.01], [1e-4, 1e-4], 1e300)
    assert float(y[1]) == pytest.approx(0.02, abs=1e-12)  # across +-pi, not -2 pi + 0.02


def test_the_current_is_seen_only_by_the_water_track(ekf):
    """H of the bottom-track velocity has no current column; the water track's has (docs/navigation.md §2)."""
    x = ca.SX.sym("x", NX)
    fm = N.kinematic_model()
    current = [N.NAV_STATES.index("c_n"), N.NAV_STATES.index("c_e")]
    for name, (h, _) in fm.measurements.items():
        sparsity = ca.jacobian_sparsity(h(x), x)
        reads = set(sparsity.get_col())
        assert bool(reads & set(current)) == (name == "water_velocity"), name


def test_each_sensor_sees_its_bias_and_the_start_correlates_them():
    """h of a biased sensor is its state plus its bias (docs/navigation.md §1); at the start, the error of a
    measured state (the first sample's noise and bias) and of its bias estimate (0) have covariance -Var(b)."""
    x = ca.SX.sym("x", NX)
    fm = N.kinematic_model()
    for name, (h, _) in fm.measurements.items():
        reads = set(ca.jacobian_sparsity(h(x), x).get_col())
        components = {"water_velocity": ("u", "v", "w")}.get(name, N.NAV_MEASUREMENTS[name][0])
        for c in components:
            assert N.NAV_STATES.index(f"b_{c}") in reads, (name, c)
    P0 = np.arange(1.0, NX + 1)
    P = np.asarray(N.initial_covariance(P0))
    i, j = N.NAV_STATES.index("psi"), N.NAV_STATES.index("b_psi")
    assert P[i, j] == P[j, i] == -P0[j] and P[i, i] == P0[i]
    b_q = N.NAV_STATES.index("b_q")  # the gyros' rates are no state: their biases start uncorrelated
    assert np.count_nonzero(P[b_q]) == 1 and P[b_q, b_q] == P0[b_q]


def test_a_bias_decays_as_its_gauss_markov_process(ekf):
    """Without noise, b' = -k b: after one step b exp(-k dt) to RK4's accuracy."""
    x = _state(b_x=0.4, u=1.0)
    dt, k = 0.05, np.full(NK, 1 / 10)
    x_next, _ = ekf["predict"](x, np.eye(NX), np.zeros(4), dt, np.zeros(NW), k)
    assert float(x_next[N.NAV_STATES.index("b_x")]) == pytest.approx(0.4 * math.exp(-dt / 10), rel=1e-10)

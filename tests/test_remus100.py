"""The REMUS 100 plant (docs/remus100.md): parameters, CasADi against SymPy, structure, open loop.

* The parameter file: every run-time parameter has a value, a unit and a source; the geometry
  gives Fossen's 1.6 m, 0.19 m, 31.9 kg.
* ``derivation/remus100.py`` (CasADi) against ``derivation/symbolic/remus100.py`` (SymPy, derived
  from the definitions) at seeded random points, relative to max(1, |a|, |b|), 1e-10: the mass
  matrix, every load, the right-hand side with a time-varying current, the actuator forces, the
  allocation and the paper's 5-DOF parameters.
* Structure: M symmetric positive definite; C_RB and C_A skew-symmetric (exactly, in SymPy), so
  that with damping, lift, cross-flow and restoring off the kinetic energy is conserved along an
  RK4 trajectory to the method's order; Property 8.1; the roll and pitch natural frequencies of
  the linearised model against their closed form.
* Open loop against what Fossen and Prestero state: tests/test_remus100_open_loop.py.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
import sympy as sp
from remus100_functions import DEFAULT, P0, POINTS, RTOL, ZERO3, functions, pvec, rel, simulate  # noqa: F401

from derivation import layout
from derivation import remus100 as R
from derivation import remus100_parameters as RP
from derivation.symbolic import remus100 as SR


@pytest.fixture(scope="module")
def cas():
    return functions()


# --- random points ----------------------------------------------------------------------------

def random_params(rng):
    """The documented parameters scaled by factors in [0.7, 1.3], with CG and CB offsets in every axis."""
    v = {k: val * rng.uniform(0.7, 1.3) for k, val in DEFAULT.items()}
    for k in ("x_g", "y_g", "x_b", "y_b", "z_b"):
        v[k] = rng.uniform(-0.02, 0.02)
    v["munk_factor"] = rng.uniform(0, 1)
    v["buoyancy"] = v["m"] * v["g"] * rng.uniform(0.97, 1.03)
    return v


def random_point(rng):
    state = np.concatenate([rng.uniform(-50, 50, 3), rng.uniform(-1.2, 1.2, 2), rng.uniform(-3, 3, 1),
                            [rng.uniform(-0.5, 3.0)], rng.uniform(-0.8, 0.8, 2), rng.uniform(-1, 1, 3)])
    return dict(state=state, current=rng.uniform(-1, 1, 3), current_dot=rng.uniform(-0.3, 0.3, 3),
                acceleration=rng.uniform(-0.3, 0.3, 3),
                forces=rng.uniform(-50, 50, 6), act=np.array([rng.uniform(-1600, 1600), *rng.uniform(-0.4, 0.4, 2)]),
                demand=np.array([rng.uniform(-30, 30), *rng.uniform(-3, 3, 2)]), params=random_params(rng))


def sym_point(pt):
    d = dict(zip(R.STATE_NAMES, pt["state"]))
    d.update(zip(SR.CURRENT_NAMES, pt["current"]))
    d.update(zip(SR.CURRENT_RATE_NAMES, pt["current_dot"]))
    d.update(zip(SR.CURRENT_ACCELERATION_NAMES, pt["acceleration"]))
    d.update(zip(SR.TAU_NAMES, pt["forces"]))
    d.update(zip(SR.ACTUATOR_NAMES, pt["act"]))
    d.update(zip(SR.DEMAND_NAMES, pt["demand"]))
    d.update(pt["params"])
    return d


@pytest.fixture(scope="module")
def points():
    rng = np.random.default_rng(20240601)
    return [random_point(rng) for _ in range(POINTS)]


@pytest.fixture(scope="module")
def sym():
    M, b, kin = SR.dynamics()
    nu_c, nu_c_dot = SR.current()
    nu_r = SR.relative_velocity()
    S = SR.S
    return {
        "M": SR.numeric(M), "b": SR.numeric(b), "kin": SR.numeric(kin),
        "crb": SR.numeric(SR.coriolis_rigid_body(S.nu) * S.nu),
        "ca": SR.numeric(SR.coriolis_added_mass(S.nu) * S.nu),
        "damp": SR.numeric(SR.damping_matrix(S.nu) * S.nu),
        "lift": SR.numeric(SR.lift_drag(S.nu)), "cross": SR.numeric(SR.crossflow(S.nu)),
        "g": SR.numeric(SR.restoring()), "current": SR.numeric(sp.Matrix.vstack(nu_c, nu_c_dot)),
        "nu_r": SR.numeric(nu_r), "act": SR.numeric(SR.actuator_forces()),
        "alloc": SR.numeric(sp.Matrix(SR.allocation())),
    }


# --- the parameter file -------------------------------------------------------------------------

def test_every_parameter_has_a_value_a_unit_and_a_source():
    assert tuple(RP.PARAMETERS) == R.REMUS100_PARAMS
    assert tuple(RP.ACTUATORS) == R.REMUS100_ACTUATOR_PARAMS
    for group in (RP.INPUTS, RP.PARAMETERS, RP.ACTUATORS):
        for name, (value, unit, source) in group.items():
            assert math.isfinite(value) and unit and len(source) > 8, name
    assert len(R.REMUS100_PARAMS) == len(set(R.REMUS100_PARAMS)) == 50
    assert RP.vector() == [RP.PARAMETERS[n][0] for n in R.REMUS100_PARAMS]


def test_the_geometry_gives_fossens_vehicle():
    """MSS remus100.m l.3-4: length 1.6 m, diameter 19 cm, mass 31.9 kg; neutrally buoyant."""
    v = DEFAULT
    assert v["L_hull"] == 1.6 and v["D_hull"] == 0.19
    assert abs(v["m"] - 31.9) < 0.005
    assert v["buoyancy"] == v["m"] * v["g"]
    assert abs(v["g"] - 9.8218) < 1e-4                      # WGS-84 at 63.45 deg N
    assert v["z_g"] == 0.02 and v["x_rudder"] == v["x_stern"] < 0
    # the spheroid's added masses are smaller than the mass in surge, about it in sway and heave
    assert 0 < -v["X_udot"] < 0.05 * v["m"] and 0.8 * v["m"] < -v["Y_vdot"] < 1.0 * v["m"]
    assert abs(v["Cd_crossflow"] - 1.1977) < 1e-4           # Hoerner at B/2T = 0.5


# --- CasADi against SymPy -----------------------------------------------------------------------

PIECES = ("crb", "ca", "damp", "lift", "cross")


def test_loads_match_the_sympy_derivation(cas, sym, points):
    worst = {k: 0.0 for k in PIECES + ("g", "current", "nu_r", "M")}
    for pt in points:
        d, p = sym_point(pt), pvec(pt["params"])
        nu = pt["state"][6:12]
        for k in PIECES:
            worst[k] = max(worst[k], rel(np.array(cas[k](nu, p)).ravel(), sym[k](d).ravel()))
        worst["g"] = max(worst["g"], rel(np.array(cas["g"](pt["state"], p)).ravel(), sym["g"](d).ravel()))
        nu_c, nu_c_dot = cas["current"](pt["state"], pt["current"], pt["current_dot"])
        got = np.concatenate([np.array(nu_c).ravel(), np.array(nu_c_dot).ravel()])
        worst["current"] = max(worst["current"], rel(got, sym["current"](d).ravel()))
        worst["nu_r"] = max(worst["nu_r"], rel(np.array(cas["nu_r"](pt["state"], pt["current"])).ravel(),
                                                sym["nu_r"](d).ravel()))
        worst["M"] = max(worst["M"], rel(np.array(cas["M"](p)), sym["M"](d)))
    assert max(worst.values()) < RTOL, worst


def test_rhs_matches_the_sympy_derivation(cas, sym, points):
    worst = 0.0
    for pt in points:
        d, p = sym_point(pt), pvec(pt["params"])
        got = np.array(cas["rhs"](pt["state"], pt["current"], pt["current_dot"], pt["acceleration"], pt["forces"], p)).ravel()
        nu_dot = np.linalg.solve(sym["M"](d), sym["b"](d).ravel())
        worst = max(worst, rel(got, np.concatenate([sym["kin"](d).ravel(), nu_dot])))
    assert worst < RTOL


def test_actuators_and_allocation_match_the_sympy_derivation(cas, sym, points):
    worst_act = worst_alloc = 0.0
    with np.errstate(invalid="ignore"):  # the Piecewise branches are evaluated both
        for k, pt in enumerate(points):
            d, p = sym_point(pt), pvec(pt["params"])
            nu = pt["state"][6:12].copy()
            if k % 5 == 0:          # below the fins' speed floor
                nu[0:3] *= 0.1
                d.update(u=nu[0], v=nu[1], w=nu[2])
            worst_act = max(worst_act, rel(np.array(cas["act"](pt["act"], nu, p)).ravel(), sym["act"](d).ravel()))
            worst_alloc = max(worst_alloc, rel(np.array(cas["alloc"](pt["demand"], nu, p)).ravel(),
                                               sym["alloc"](d).ravel()))
    assert worst_act < RTOL and worst_alloc < RTOL, (worst_act, worst_alloc)


def test_paper_parameters_match_the_sympy_derivation(points):
    for pt in points[:10]:
        speed = float(np.random.default_rng(int(pt["state"][0] * 1e6) % 2**32).uniform(0.3, 2.5))
        a = R.paper_model_parameters(pt["params"], speed)
        b = SR.paper_model_parameters(pt["params"], speed)
        assert set(a) == set(b) == set(R.PAPER_MODEL_PARAMS) >= set(layout.VEHICLE_PARAMS)
        assert rel([a[k] for k in R.PAPER_MODEL_PARAMS], [b[k] for k in R.PAPER_MODEL_PARAMS]) < RTOL


# --- the allocation inverts the actuators -----------------------------------------------------

def test_allocation_inverts_the_actuator_maps(cas):
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(200):
        nu = np.array([rng.uniform(0.6, 2.5), *rng.uniform(-0.2, 0.2, 2), *rng.uniform(-0.5, 0.5, 3)])
        demand = np.array([rng.uniform(-3, 40), *rng.uniform(-5, 5, 2)])
        n, ds, dr = np.array(cas["alloc"](demand, nu, P0)).ravel()
        f = np.array(cas["act"]([n, dr, ds], nu, P0)).ravel()
        worst = max(worst, rel(f[[0, 4, 5]], demand))
    assert worst < 1e-10
    # below the floor the fin moments are (U / U_min)^2 of the demand
    nu = np.array([0.25, 0, 0, 0, 0, 0])
    n, ds, dr = np.array(cas["alloc"]([10.0, 1.0, -1.0], nu, P0)).ravel()
    f = np.array(cas["act"]([n, dr, ds], nu, P0)).ravel()
    ratio = (0.25 / DEFAULT["U_alloc_min"]) ** 2
    assert abs(f[4] - ratio) < 1e-12 and abs(f[5] + ratio) < 1e-12 and abs(f[0] - 10.0) < 1e-10
    # at rest the fins do nothing and the propeller alone gives the thrust, both signs
    for X in (5.0, -5.0):
        n, ds, dr = np.array(cas["alloc"]([X, 0.0, 0.0], np.zeros(6), P0)).ravel()
        assert np.sign(n) == np.sign(X) and abs(np.array(cas["act"]([n, dr, ds], np.zeros(6), P0))[0, 0] - X) < 1e-10


def test_fin_moments_bring_their_side_forces(cas):
    nu = np.array([1.5, 0.1, -0.05, 0, 0, 0])
    f = np.array(cas["act"]([0.0, 0.1, 0.0], nu, P0)).ravel()
    assert f[5] == pytest.approx(DEFAULT["x_rudder"] * f[1], rel=1e-14) and f[5] > 0 and f[1] < 0
    f = np.array(cas["act"]([0.0, 0.0, 0.1], nu, P0)).ravel()
    assert f[4] == pytest.approx(-DEFAULT["x_stern"] * f[2], rel=1e-14) and f[4] < 0
    # they grow with the square of the speed through the water
    f2 = np.array(cas["act"]([0.0, 0.0, 0.1], 2 * nu, P0)).ravel()
    assert f2[4] == pytest.approx(4 * f[4], rel=1e-14)


# --- structure --------------------------------------------------------------------------------

def test_mass_matrix_is_symmetric_positive_definite(cas, points):
    for p in [P0] + [pvec(pt["params"]) for pt in points[:50]]:
        M = np.array(cas["M"](p))
        assert np.max(np.abs(M - M.T)) <= 1e-14 * np.max(np.abs(M))
        assert np.min(np.linalg.eigvalsh((M + M.T) / 2)) > 0
    M = SR.rigid_body_mass() + SR.added_mass()
    assert sp.simplify(M - M.T) == sp.zeros(6)


def test_coriolis_matrices_are_skew_symmetric(cas, points):
    S = SR.S
    for C in (SR.coriolis_rigid_body(S.nu), SR.coriolis_added_mass(S.nu),
              SR.coriolis_rigid_body_velocity_independent(S.nu[3:6, 0])):
        assert sp.expand(C + C.T) == sp.zeros(6)
    # the CasADi products do no work
    for pt in points:
        nu, p = pt["state"][6:12], pvec(pt["params"])
        for k in ("crb", "ca"):
            assert abs(float(np.dot(nu, np.array(cas[k](nu, p)).ravel()))) < 1e-12 * max(1, np.dot(nu, nu))


def test_property_8_1_and_the_current_acceleration_term():
    """Fossen 2021, Property 8.1: with the linear-velocity-independent C_RB(omega),
    M_RB nu' + C_RB nu = M_RB nu_r' + C_RB nu_r + M_RB (R^T v_c', 0), since
    nu_c' = R^T v_c' - omega x nu_c (checked against the chain rule at random points in
    test_loads_match_the_sympy_derivation): the last term vanishes for a current constant in NED."""
    S = SR.S
    omega = S.nu[3:6, 0]
    a = sp.Matrix(sp.symbols("a1:4", real=True))   # nu_c, any vector
    b = sp.Matrix(sp.symbols("b1:4", real=True))   # R^T v_c', any vector
    MRB = SR.rigid_body_mass()
    C = SR.coriolis_rigid_body_velocity_independent(omega)
    nu_c6 = sp.Matrix.vstack(a, sp.zeros(3, 1))
    nu_c_dot6 = sp.Matrix.vstack(b - omega.cross(a), sp.zeros(3, 1))
    residual = MRB * nu_c_dot6 + C * nu_c6 - MRB * sp.Matrix.vstack(b, sp.zeros(3, 1))
    assert sp.expand(residual) == sp.zeros(6, 1)
    # the velocity-independent and Fossen's m2c parametrisations give the same force
    assert sp.expand(C * S.nu - SR.coriolis_rigid_body(S.nu) * S.nu) == sp.zeros(6, 1)


def test_zero_current_gives_exactly_the_current_free_model(cas, points):
    """With the current zero the right-hand side is, bit for bit, the one built without a current
    (every current term a structural zero), and the sum of the current-free loads."""
    p_sym, params = R.symbols()
    s_sym, f_sym = ca.SX.sym("s", 12), ca.SX.sym("f", 6)
    free = ca.Function("free", [s_sym, f_sym, p_sym], [R.rhs(s_sym, ZERO3, ZERO3, f_sym, params)])
    for pt in points[:40]:
        p, s, f = pvec(pt["params"]), pt["state"], pt["forces"]
        got = np.array(cas["rhs"](s, np.zeros(3), np.zeros(3), np.zeros(3), f, p)).ravel()
        assert np.array_equal(got, np.array(free(s, f, p)).ravel())
        nu = s[6:12]
        b = (f + np.array(cas["lift"](nu, p)).ravel() + np.array(cas["cross"](nu, p)).ravel()
             - np.array(cas["damp"](nu, p)).ravel() - np.array(cas["crb"](nu, p)).ravel()
             - np.array(cas["ca"](nu, p)).ravel() - np.array(cas["g"](s, p)).ravel())
        assert rel(np.array(cas["b"](s, ZERO3, ZERO3, ZERO3, f, p)).ravel(), b) < 1e-14


def test_a_vehicle_at_rest_in_the_water_drifts_with_a_steady_current(cas):
    psi = 0.7
    v_c = np.array([0.4, -0.3, 0.05])
    R_T = np.array([[math.cos(psi), math.sin(psi), 0], [-math.sin(psi), math.cos(psi), 0], [0, 0, 1]])
    s = np.concatenate([[1.0, 2.0, 3.0, 0.0, 0.0, psi], R_T @ v_c, [0, 0, 0]])
    x_dot = np.array(cas["rhs"](s, v_c, np.zeros(3), np.zeros(3), np.zeros(6), P0)).ravel()
    assert np.max(np.abs(x_dot[0:3] - v_c)) < 1e-15 and np.max(np.abs(x_dot[3:])) < 1e-15


def test_the_derivative_at_rest_is_finite_and_the_differences_agree():
    """At rest in still water (where the REMUS's runs start) the plant's Jacobian is finite and equals
    central differences: sqrt and atan2, whose derivatives are infinite and 0/0 there, take their
    value 0 on branches of their own (``remus100.speed``, ``lift_drag``), and every term they enter
    vanishes with U_r^2 or a velocity (the forward sensitivities of derivation/sensitivity.py took
    0 times infinity, NaN, before)."""
    s, p = ca.SX.sym("s", 12), ca.SX.sym("p", len(layout.REMUS100_PARAMS))
    params = R.named(p)
    rhs = R.rhs(s, ZERO3, ZERO3, ca.DM.zeros(6), params)
    f = ca.Function("f", [s, p], [rhs, ca.jacobian(rhs, s)])
    rest = np.r_[1.0, 2.0, 3.0, 0.0, 0.05, 0.7, np.zeros(6)]
    _, jac = (np.asarray(a) for a in f(rest, P0))
    assert np.all(np.isfinite(jac))
    eps = 1e-7
    fd = np.column_stack([(np.asarray(f(rest + eps * e, P0)[0]) - np.asarray(f(rest - eps * e, P0)[0])).ravel()
                          / (2 * eps) for e in np.eye(12)])
    assert np.max(np.abs(fd - jac)) <= 1e-6 * max(1.0, np.max(np.abs(jac))), np.max(np.abs(fd - jac))


def test_a_neutrally_buoyant_hull_at_rest_in_accelerating_water_follows_it(cas):
    """The Froude-Krylov force (issue 22): in water that accelerates uniformly, the pressure gradient that
    accelerates it pushes the hull with rho V a_c, so a neutrally buoyant hull with its CG at the CB,
    at rest relative to the water, accelerates with it exactly (u'/a_c = 1; without the force it was the
    added-mass fraction M^-1 M_A).  With the CG 2 cm below the CB (Fossen's z_g) the pendulum pitches."""
    psi = 0.7
    v_c = np.array([0.4, -0.3, 0.05])
    R_T = np.array([[math.cos(psi), math.sin(psi), 0], [-math.sin(psi), math.cos(psi), 0], [0, 0, 1]])
    s = np.concatenate([[1.0, 2.0, 3.0, 0.0, 0.0, psi], R_T @ v_c, [0, 0, 0]])
    a_c = np.array([0.1, -0.05, 0.02])
    centred = pvec({**DEFAULT, "z_g": 0.0})
    x_dot = np.array(cas["rhs"](s, v_c, a_c, a_c, np.zeros(6), centred)).ravel()
    assert rel(x_dot[6:9], R_T @ a_c) < 1e-14 and np.max(np.abs(x_dot[9:])) < 1e-15
    assert x_dot[6] / (R_T @ a_c)[0] == pytest.approx(1.0, rel=1e-14)
    # the CG below the CB: M nu' = M_A nu_c' + the force at the CB; the hull pitches (q' != 0)
    x_dot = np.array(cas["rhs"](s, v_c, a_c, a_c, np.zeros(6), P0)).ravel()
    M = np.array(cas["M"](P0))
    MA = -np.diag([DEFAULT[n] for n in ("X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot")])
    buoyant_mass = DEFAULT["buoyancy"] / DEFAULT["g"]
    expected = np.linalg.solve(M, MA @ np.concatenate([R_T @ a_c, np.zeros(3)])
                               + np.concatenate([buoyant_mass * R_T @ a_c, np.zeros(3)]))
    assert rel(x_dot[6:], expected) < 1e-13 and abs(x_dot[10]) > 1e-4


def _ideal_fluid(values, munk):
    v = dict(values)
    for k in ("D11", "D22", "D33", "D44", "D55", "D66", "CD_0", "CL_alpha", "CD_induced", "Cd_crossflow"):
        v[k] = 0.0
    v["z_b"], v["buoyancy"], v["munk_factor"] = v["z_g"], v["m"] * v["g"], munk
    return pvec(v)


@pytest.mark.parametrize("munk", [0.0, 1.0])
def test_kinetic_energy_is_conserved_in_an_ideal_fluid(cas, munk):
    """Damping, lift, cross-flow and restoring off, no input: T = nu^T M nu / 2 is constant; the
    RK4 drift falls as h^4."""
    p = _ideal_fluid(DEFAULT, munk)
    x0 = np.array([0, 0, 0, 0.1, -0.2, 0.3, 1.2, 0.3, -0.2, 0.8, -0.4, 0.5])
    T0 = float(cas["energy"](x0, p))
    drift = []
    for h in (0.02, 0.01):
        X = simulate(cas["rk4"], x0, np.zeros(6), p, h, 20.0)
        T = np.array([float(cas["energy"](X[:, k], p)) for k in range(0, X.shape[1], 50)])
        drift.append(np.max(np.abs(T - T0)) / T0)
    assert drift[1] < 1e-7, drift
    assert 10 < drift[0] / drift[1] < 32, drift  # fourth order: 16


def _jacobian_at_rest(cas, p):
    x0, eps = np.zeros(12), 1e-6
    A = np.zeros((12, 12))
    for j in range(12):
        e = np.zeros(12)
        e[j] = eps
        fp = np.array(cas["rhs"](x0 + e, ZERO3, ZERO3, ZERO3, np.zeros(6), p)).ravel()
        fm = np.array(cas["rhs"](x0 - e, ZERO3, ZERO3, ZERO3, np.zeros(6), p)).ravel()
        A[:, j] = (fp - fm) / (2 * eps)
    return A


def restoring_frequencies(values):
    """Closed form: omega^2 = W BG / (M_ii - M_ij^2 / M_jj), the roll (pitch) inertia about the CO
    less its coupling to sway (surge) through m z_g; BG = z_g - z_b is the metacentric height of
    a submerged body (GM_T = GM_L = BG)."""
    v = values
    m, zg = v["m"], v["z_g"]
    WBG = m * v["g"] * zg - v["buoyancy"] * v["z_b"]
    M11, M22 = m - v["X_udot"], m - v["Y_vdot"]
    M44, M55 = v["I_x"] + m * zg ** 2 - v["K_pdot"], v["I_y"] + m * zg ** 2 - v["M_qdot"]
    return math.sqrt(WBG / (M44 - (m * zg) ** 2 / M22)), math.sqrt(WBG / (M55 - (m * zg) ** 2 / M11))


def test_roll_and_pitch_natural_frequencies(cas):
    v = dict(DEFAULT)
    for k in ("D11", "D22", "D33", "D44", "D55", "D66", "CD_0", "CL_alpha", "CD_induced", "Cd_crossflow"):
        v[k] = 0.0
    A = _jacobian_at_rest(cas, pvec(v))
    lam = np.linalg.eigvals(A)
    oscill = np.sort(np.abs(lam.imag[lam.imag > 1e-6]))
    w_roll, w_pitch = restoring_frequencies(v)
    assert len(oscill) == 2
    assert rel(oscill, sorted([w_roll, w_pitch])) < 1e-6
    assert np.max(np.abs(lam.real)) < 1e-6
    # Fossen's Dmtrx.m uses sqrt(W BG / M_ii) without the coupling: 2 % low in roll
    M44 = v["I_x"] + v["m"] * v["z_g"] ** 2 - v["K_pdot"]
    assert 0.01 < w_roll / math.sqrt(v["m"] * v["g"] * v["z_g"] / M44) - 1 < 0.03


# --- the paper's 5-DOF parameters ------------------------------------------------------------

def test_paper_parameters_reproduce_the_resistance_and_are_positive(cas):
    for U0 in (0.5, 1.0, 1.5, 2.5):
        q = R.paper_model_parameters(DEFAULT, U0)
        assert all(q[k] > 0 for k in R.PAPER_MODEL_PARAMS)
        ahead = [U0, 0, 0, 0, 0, 0]
        resistance = -(np.array(cas["lift"](ahead, P0)) - np.array(cas["damp"](ahead, P0)))[0, 0]
        assert (q["X_u"] + q["X_uu"] * U0) * U0 == pytest.approx(resistance, rel=1e-12)
        # the heave slope at U0 is the model's (CasADi AD at w = 0, forward speed U0)
        nu = ca.SX.sym("nu", 6)
        p_sym, params = R.symbols()
        Z = (R.lift_drag(params, nu) + R.crossflow(params, nu) - R.linear_damping(params, nu))[2]
        dZdw = ca.Function("dZdw", [nu, p_sym], [ca.jacobian(Z, nu)[2]])
        assert q["Z_w"] == pytest.approx(-float(dZdw([U0, 0, 0, 0, 0, 0], P0)), rel=1e-12)
    M = np.array(cas["M"](P0))
    q = R.paper_model_parameters(DEFAULT, 1.5)
    masses = [q[k] for k in ("m11", "m22", "m33", "m55", "m66")]
    assert masses == pytest.approx(np.diag(M)[[0, 1, 2, 4, 5]], rel=1e-15)
    assert q["W_GM"] == pytest.approx(DEFAULT["m"] * DEFAULT["g"] * DEFAULT["z_g"], rel=1e-15)

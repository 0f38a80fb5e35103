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
* Open loop against what Fossen and Prestero state (docs/remus100.md §8 gives the table).
"""
from __future__ import annotations

import math
import os
import shutil
import subprocess

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from derivation import layout
from derivation import remus100 as R
from derivation import remus100_parameters as RP
from derivation.symbolic import remus100 as SR

RTOL = 1e-10
POINTS = 150
ZERO3 = ca.DM.zeros(3)


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.maximum(np.abs(a), np.abs(b)))))


# --- CasADi functions of the pieces ---------------------------------------------------------------

@pytest.fixture(scope="module")
def cas():
    p, params = R.symbols()
    s = ca.SX.sym("s", 12)
    c = ca.SX.sym("c", 3)
    cd = ca.SX.sym("cd", 3)
    f = ca.SX.sym("f", 6)
    nu6 = ca.SX.sym("nu", 6)
    act = ca.SX.sym("act", 3)  # n, delta_r, delta_s
    dem = ca.SX.sym("dem", 3)  # tau_u, tau_q, tau_r
    M, b = R.dynamics(s, c, cd, f, params)
    nu_c, nu_c_dot = R.current_body(s, c, cd)
    fn = {
        "rhs": ca.Function("rhs", [s, c, cd, f, p], [R.rhs(s, c, cd, f, params)]),
        "M": ca.Function("M", [p], [R.mass_matrix(params)]),
        "b": ca.Function("b", [s, c, cd, f, p], [b]),
        "crb": ca.Function("crb", [nu6, p], [R.rigid_body_coriolis(params, nu6)]),
        "ca": ca.Function("ca", [nu6, p], [R.added_mass_coriolis(params, nu6)]),
        "damp": ca.Function("damp", [nu6, p], [R.linear_damping(params, nu6)]),
        "lift": ca.Function("lift", [nu6, p], [R.lift_drag(params, nu6)]),
        "cross": ca.Function("cross", [nu6, p], [R.crossflow(params, nu6)]),
        "g": ca.Function("g", [s, p], [R.restoring(params, s[3], s[4])]),
        "current": ca.Function("current", [s, c, cd], [nu_c, nu_c_dot]),
        "nu_r": ca.Function("nu_r", [s, c], [R.relative_velocity(s, c)]),
        "act": ca.Function("act", [act, nu6, p], [R.actuator_forces(act[0], act[1], act[2], nu6, params)]),
        "alloc": ca.Function("alloc", [dem, nu6, p],
                             [ca.vertcat(*R.allocation(dem[0], dem[1], dem[2], nu6, params))]),
        "energy": ca.Function("energy", [s, p], [R.kinetic_energy(s, params)]),
    }
    # one RK4 step of the free plant (ideal forces), for the simulations
    h = ca.SX.sym("h")
    free = fn["rhs"]
    k1 = free(s, ZERO3, ZERO3, f, p)
    k2 = free(s + h / 2 * k1, ZERO3, ZERO3, f, p)
    k3 = free(s + h / 2 * k2, ZERO3, ZERO3, f, p)
    k4 = free(s + h * k3, ZERO3, ZERO3, f, p)
    fn["rk4"] = ca.Function("rk4", [s, f, p, h], [s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    # and of the plant driven by its actuators (constant commands)
    nu_r = R.relative_velocity(s, ZERO3)
    driven = ca.Function("driven", [s, act, p], [
        R.rhs(s, ZERO3, ZERO3, R.actuator_forces(act[0], act[1], act[2], nu_r, params), params)])
    k1 = driven(s, act, p)
    k2 = driven(s + h / 2 * k1, act, p)
    k3 = driven(s + h / 2 * k2, act, p)
    k4 = driven(s + h * k3, act, p)
    fn["rk4_act"] = ca.Function("rk4_act", [s, act, p, h], [s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    return fn


def simulate(step, x0, u, p, h, T):
    """States at every step (12 x (N + 1)) of a CasADi RK4 step held at the constant input ``u``."""
    n = int(round(T / h))
    many = step.mapaccum(n)
    X = np.array(many(x0, np.repeat(np.reshape(u, (-1, 1)), n, 1), np.repeat(np.reshape(p, (-1, 1)), n, 1), h))
    return np.hstack([np.reshape(x0, (12, 1)), X])


DEFAULT = RP.values()
P0 = np.array(RP.vector())


def pvec(values):
    return np.array([values[n] for n in R.REMUS100_PARAMS])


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
                forces=rng.uniform(-50, 50, 6), act=np.array([rng.uniform(-1600, 1600), *rng.uniform(-0.4, 0.4, 2)]),
                demand=np.array([rng.uniform(-30, 30), *rng.uniform(-3, 3, 2)]), params=random_params(rng))


def sym_point(pt):
    d = dict(zip(R.STATE_NAMES, pt["state"]))
    d.update(zip(SR.CURRENT_NAMES, pt["current"]))
    d.update(zip(SR.CURRENT_RATE_NAMES, pt["current_dot"]))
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
        got = np.array(cas["rhs"](pt["state"], pt["current"], pt["current_dot"], pt["forces"], p)).ravel()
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
        got = np.array(cas["rhs"](s, np.zeros(3), np.zeros(3), f, p)).ravel()
        assert np.array_equal(got, np.array(free(s, f, p)).ravel())
        nu = s[6:12]
        b = (f + np.array(cas["lift"](nu, p)).ravel() + np.array(cas["cross"](nu, p)).ravel()
             - np.array(cas["damp"](nu, p)).ravel() - np.array(cas["crb"](nu, p)).ravel()
             - np.array(cas["ca"](nu, p)).ravel() - np.array(cas["g"](s, p)).ravel())
        assert rel(np.array(cas["b"](s, ZERO3, ZERO3, f, p)).ravel(), b) < 1e-14


def test_a_vehicle_at_rest_in_the_water_drifts_with_a_steady_current(cas):
    psi = 0.7
    v_c = np.array([0.4, -0.3, 0.05])
    R_T = np.array([[math.cos(psi), math.sin(psi), 0], [-math.sin(psi), math.cos(psi), 0], [0, 0, 1]])
    s = np.concatenate([[1.0, 2.0, 3.0, 0.0, 0.0, psi], R_T @ v_c, [0, 0, 0]])
    x_dot = np.array(cas["rhs"](s, v_c, np.zeros(3), np.zeros(6), P0)).ravel()
    assert np.max(np.abs(x_dot[0:3] - v_c)) < 1e-15 and np.max(np.abs(x_dot[3:])) < 1e-15
    # in water that accelerates, it follows with the added-mass fraction M^-1 M_A (no Froude-Krylov term)
    a_c = np.array([0.1, 0.0, 0.0])
    x_dot = np.array(cas["rhs"](s, v_c, a_c, np.zeros(6), P0)).ravel()
    M = np.array(cas["M"](P0))
    MA = -np.diag([DEFAULT[n] for n in ("X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot")])
    expected = np.linalg.solve(M, MA @ np.concatenate([R_T @ a_c, np.zeros(3)]))
    assert rel(x_dot[6:], expected) < 1e-14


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
        fp = np.array(cas["rhs"](x0 + e, ZERO3, ZERO3, np.zeros(6), p)).ravel()
        fm = np.array(cas["rhs"](x0 - e, ZERO3, ZERO3, np.zeros(6), p)).ravel()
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


# --- open loop against what is published -----------------------------------------------------

@pytest.fixture(scope="module")
def cruise(cas):
    """Straight run from 1 m/s at the rated 1525 rpm, fins at zero, 150 s (h = 0.05 s)."""
    x0 = np.array([0, 0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 0])
    return simulate(cas["rk4_act"], x0, [1525.0, 0.0, 0.0], P0, 0.05, 150.0)


def test_steady_speed_at_rated_shaft_speed(cruise):
    """MSS remus100.m l.4-5: 'The maximum speed of 2.5 m/s is obtained when the propeller runs at
    1525 rpm in zero currents.' Tolerance 0.05 m/s, half a unit of the stated last digit; the
    model gives 2.540 m/s (Fossen's own remus100.m, run in GNU Octave, 2.5396 m/s)."""
    u = cruise[6]
    assert abs(u[-1] - u[-200]) < 1e-4                    # settled
    assert abs(u[-1] - 2.5) <= 0.05
    # the propeller's torque rolls the vehicle until W BG sin(phi) balances K_prop / 10
    assert 0.5 < math.degrees(cruise[3, -1]) < 1.5


def test_turning_circle_at_fixed_rudder(cas, cruise):
    """Rudder 15 deg at 1525 rpm from the straight run: a steady turn to starboard (positive
    delta_r gives a positive yaw moment, MSS remus100.m l.240, l.252). No published turning
    circle of Fossen's model was found; the radius is held against this model's own steady-turn
    relation U / r and against the circle fitted to the path (MARKED: model-internal), and is
    reported with Prestero's in docs/remus100.md §8."""
    X = simulate(cas["rk4_act"], cruise[:, -1], [1525.0, math.radians(15), 0.0], P0, 0.02, 120.0)
    tail = X[:, -1500:]                                    # the last 30 s
    U, r = np.hypot(tail[6], tail[7]), tail[11]
    assert np.ptp(r) < 1e-4 * np.mean(r) and np.mean(r) > 0
    R_turn = np.mean(U) / np.mean(r)
    A = np.c_[2 * tail[0], 2 * tail[1], np.ones(tail.shape[1])]
    c = np.linalg.lstsq(A, tail[0] ** 2 + tail[1] ** 2, rcond=None)[0]
    assert math.sqrt(c[2] + c[0] ** 2 + c[1] ** 2) == pytest.approx(R_turn, rel=2e-3)
    assert 15.0 < R_turn < 25.0                            # 18.3 m (docs/remus100.md §8)


def test_tightest_turn_at_the_reference_speed(cas):
    """The REMUS's tightest steady turn at the Section 5 reference's 1 m/s: 602.5 rpm (1 m/s straight
    ahead), then the rudder at its 20 deg limit. Radius U / r = 18.9 m, which is why the right-angle
    corners cannot be flown within 2 m and the rounded reference uses 25 m (docs/remus100_study.md
    §1; MARKED: model-internal regression, no published value at this speed)."""
    x0 = simulate(cas["rk4_act"], np.r_[np.zeros(6), 1.0, np.zeros(5)], [602.5, 0.0, 0.0], P0, 0.05, 150.0)[:, -1]
    assert abs(x0[6] - 1.0) < 1e-3
    X = simulate(cas["rk4_act"], x0, [602.5, math.radians(20), 0.0], P0, 0.05, 200.0)
    tail = X[:, -400:]
    U, r = np.hypot(tail[6], tail[7]), tail[11]
    assert np.ptp(r) < 1e-3 * np.mean(r) and np.mean(r) > 0
    assert np.mean(U) / np.mean(r) == pytest.approx(18.9, abs=0.05)
    assert math.degrees(np.mean(r)) == pytest.approx(2.95, abs=0.01)


def test_pitch_response_to_a_stern_plane_step(cas):
    """MSS remus100.m revision 2024-06-23: 'A positive delta_s will result in a negative pitch'.
    Stern planes -4 deg at 900 rpm (1.50 m/s): the bow rises and settles where the fins' moment
    equals the restoring moment, theta = asin(-x_s k_s delta_s / (W z_g)) (MARKED: the closed
    form of this model, not a published number; Prestero's step is in docs/remus100.md §8)."""
    x0 = simulate(cas["rk4_act"], np.r_[np.zeros(6), 1.0, np.zeros(5)], [900.0, 0.0, 0.0], P0, 0.05, 150.0)[:, -1]
    assert abs(x0[6] - 1.50) < 0.01
    out = {}
    for deg in (-4.0, 4.0):
        X = simulate(cas["rk4_act"], x0, [900.0, 0.0, math.radians(deg)], P0, 0.01, 40.0)
        out[deg] = X
        u, w, theta = X[6, -1], X[8, -1], X[4, -1]
        k_s = 0.5 * DEFAULT["rho"] * (u ** 2 + w ** 2) * DEFAULT["A_stern"] * DEFAULT["CL_stern"]
        balance = DEFAULT["x_stern"] * k_s * math.radians(deg) / (DEFAULT["m"] * DEFAULT["g"] * DEFAULT["z_g"])
        # exact at an equilibrium without roll; the propeller's 0.4 deg of roll adds a slow turn
        assert math.sin(theta) == pytest.approx(balance, rel=1e-4)
        assert abs(X[10, -1]) < 1e-6
    assert out[-4.0][4, -1] > 0 > out[4.0][4, -1]
    assert math.degrees(out[-4.0][4, 100]) == pytest.approx(1.32, abs=0.02)   # 1 s after the step
    assert math.degrees(out[-4.0][4, -1]) == pytest.approx(5.52, abs=0.02)


# --- against Prestero's REMUS: the model disagrees, and the tests say so ---------------------------
# Prestero2001's numbers as transcribed in docs/remus100.md §4.3 and §8 (read off his Chapter 8
# figures of field data and of his model). Tolerance 20 %: the reading of a figure and his own model's
# fit to the field data are of that order. Fossen's coefficients are not Prestero's (docs/remus100.md
# §4.3: drag 3.8 times, fins half as effective, no Munk moments), so these checks FAIL, and are marked
# as expected failures (strict: should the model ever agree, the mark must go and the docs change).

PRESTERO_TOLERANCE = 0.20


@pytest.fixture(scope="module")
def cruise_139(cas):
    """Straight run at 835 rpm: the REMUS settles at Prestero's 1.39 m/s of his turning trial."""
    x0 = np.r_[np.zeros(6), 1.0, np.zeros(5)]
    X = simulate(cas["rk4_act"], x0, [835.0, 0.0, 0.0], P0, 0.05, 150.0)
    assert abs(X[6, -1] - 1.39) < 0.01
    return X[:, -1]


def _steady_turn(cas, x0, rudder_deg):
    X = simulate(cas["rk4_act"], x0, [835.0, math.radians(rudder_deg), 0.0], P0, 0.05, 150.0)
    tail = X[:, -400:]
    return float(np.mean(tail[11])), float(np.mean(np.hypot(tail[6], tail[7])) / np.mean(tail[11]))


@pytest.mark.xfail(strict=True, reason="Fossen's REMUS 100 turns 6.4 times slower than Prestero's "
                   "(docs/remus100.md §8): half the fin lift, linear yaw damping M66/1 s, no Munk moment")
def test_turn_at_4_deg_of_rudder_against_prestero(cas, cruise_139):
    """Prestero2001 Figs. 8-1 to 8-3: rudder 4 deg at 1.39 m/s, steady yaw rate 9.0 deg/s (radius 8.8 m)."""
    r, radius = _steady_turn(cas, cruise_139, 4.0)
    assert r > 0                                                   # starboard for delta_r > 0 (Fossen's sign)
    assert math.degrees(r) == pytest.approx(9.0, rel=PRESTERO_TOLERANCE)   # measured: 1.40 deg/s


def test_turn_at_4_deg_of_rudder_is_what_docs_report(cas, cruise_139):
    """The measured side of the row above, as docs/remus100.md §8 reports it (MARKED: model-internal)."""
    r, radius = _steady_turn(cas, cruise_139, 4.0)
    assert math.degrees(r) == pytest.approx(1.40, abs=0.01) and radius == pytest.approx(56.9, abs=0.5)


@pytest.mark.xfail(strict=True, reason="Prestero's REMUS pitches up without bound through his Munk moment; "
                   "Fossen's zeroes it and settles at 5.5 deg on the restoring moment (docs/remus100.md §8)")
def test_pitch_response_to_a_stern_plane_step_against_prestero(cas):
    """Prestero2001 Figs. 8-6 to 8-10: stern planes -4 deg at 1.50 m/s: pitch 15.5 deg after 3 s."""
    x0 = simulate(cas["rk4_act"], np.r_[np.zeros(6), 1.0, np.zeros(5)], [900.0, 0.0, 0.0], P0, 0.05, 150.0)[:, -1]
    X = simulate(cas["rk4_act"], x0, [900.0, 0.0, math.radians(-4.0)], P0, 0.01, 3.0)
    assert math.degrees(X[4, -1]) == pytest.approx(15.5, rel=PRESTERO_TOLERANCE)   # measured: 4.24 deg


# --- optional: against Fossen's own remus100.m --------------------------------------------------

MSS = os.environ.get("AUVSIM_MSS_DIR")


@pytest.mark.skipif(not (MSS and shutil.which("octave-cli")),
                    reason="set AUVSIM_MSS_DIR to an MSS checkout and install GNU Octave to run")
def test_against_fossens_remus100_in_octave(cas, tmp_path):
    """MSS remus100.m run in Octave, with the departures of docs/remus100.md §2 D1-D2 applied to a
    temporary copy (Hoerner cross-flow, the through-water speed in the propeller's advance speed
    and in the surge damping's decay) and the cross-flow density 1025 of crossFlowDrag.m."""
    src = open(os.path.join(MSS, "CRAFT", "AUV", "models", "remus100.m")).read()
    src = (src.replace("function [xdot,U,M] = remus100(", "function [xdot,U,M] = remus100_copy(")
           .replace("'cylinder'", "'Hoerner'").replace("Va = 0.944 * U;", "Va = 0.944 * U_r;")
           .replace("exp(-3 * U_g)", "exp(-3 * U_r)"))
    (tmp_path / "remus100_copy.m").write_text(src)
    rng = np.random.default_rng(3)
    rows = []
    for i in range(60):
        still = i < 30
        att = np.zeros(3) if not still else rng.uniform(-0.6, 0.6, 3)
        rates = np.r_[0, 0, rng.uniform(-0.5, 0.5)] if not still else rng.uniform(-0.5, 0.5, 3)
        rows.append(np.r_[rng.uniform(0.2, 2.5), rng.uniform(-0.4, 0.4, 2), rates, rng.uniform(-9, 9, 3),
                          att[:2], rng.uniform(-3, 3), rng.uniform(-0.3, 0.3, 2), rng.uniform(-1500, 1500),
                          0.0 if still else rng.uniform(0, 0.8), rng.uniform(-3, 3)])
    np.savetxt(tmp_path / "pts.txt", np.array(rows))
    (tmp_path / "go.m").write_text(
        f"addpath(genpath('{MSS}')); addpath('{tmp_path}'); P = load('{tmp_path}/pts.txt');\n"
        "out = zeros(size(P,1), 12);\nfor i = 1:size(P,1)\n"
        "  out(i,:) = remus100_copy(P(i,1:12)', P(i,13:15)', P(i,16), P(i,17), 0)';\nend\n"
        f"save('-ascii', '-double', '{tmp_path}/out.txt', 'out');\n")
    subprocess.run(["octave-cli", "--no-gui", "-q", str(tmp_path / "go.m")], check=False, capture_output=True)
    ref = np.loadtxt(tmp_path / "out.txt")
    v = dict(DEFAULT)
    v["Cd_crossflow"] *= 1025 / 1026
    p = pvec(v)
    worst = 0.0
    for row, fos in zip(rows, ref):
        s = np.r_[row[6:12], row[0:6]]
        cur = np.array([row[15] * math.cos(row[16]), row[15] * math.sin(row[16]), 0.0])
        nu_r = np.array(cas["nu_r"](s, cur)).ravel()
        forces = np.array(cas["act"]([row[14], row[12], row[13]], nu_r, p)).ravel()
        mine = np.array(cas["rhs"](s, cur, np.zeros(3), forces, p)).ravel()
        worst = max(worst, rel(mine, np.r_[fos[6:12], fos[0:6]]))
    assert worst < 1e-10

"""What the REMUS 100 plant's tests share (tests/test_remus100.py, tests/test_remus100_open_loop.py): CasADi
functions of every piece of derivation/remus100.py, RK4 simulation, the documented parameter vector."""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from derivation import remus100 as R
from derivation import remus100_parameters as RP

RTOL = 1e-10
POINTS = 150
ZERO3 = ca.DM.zeros(3)


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.maximum(np.abs(a), np.abs(b)))))


@functools.lru_cache(maxsize=1)
def functions():
    """CasADi functions of every piece of the plant (derivation/remus100.py), and RK4 steps of the free and
    the actuator-driven plant."""
    p, params = R.symbols()
    s = ca.SX.sym("s", 12)
    c = ca.SX.sym("c", 3)
    cd = ca.SX.sym("cd", 3)
    aw = ca.SX.sym("aw", 3)  # the water's own acceleration (the Froude-Krylov force)
    f = ca.SX.sym("f", 6)
    nu6 = ca.SX.sym("nu", 6)
    act = ca.SX.sym("act", 3)  # n, delta_r, delta_s
    dem = ca.SX.sym("dem", 3)  # tau_u, tau_q, tau_r
    M, b = R.dynamics(s, c, cd, f, params, aw)
    nu_c, nu_c_dot = R.current_body(s, c, cd)
    fn = {
        "rhs": ca.Function("rhs", [s, c, cd, aw, f, p], [R.rhs(s, c, cd, f, params, aw)]),
        "M": ca.Function("M", [p], [R.mass_matrix(params)]),
        "b": ca.Function("b", [s, c, cd, aw, f, p], [b]),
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
    k1 = free(s, ZERO3, ZERO3, ZERO3, f, p)
    k2 = free(s + h / 2 * k1, ZERO3, ZERO3, ZERO3, f, p)
    k3 = free(s + h / 2 * k2, ZERO3, ZERO3, ZERO3, f, p)
    k4 = free(s + h * k3, ZERO3, ZERO3, ZERO3, f, p)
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



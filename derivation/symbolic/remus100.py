"""SymPy twin of ``derivation/remus100.py``: the REMUS 100 six-DOF plant derived from the definitions.

Independent of the CasADi builder (which takes only the parameter names from it); each piece is
written the other way round (docs/remus100.md §7):

=====================  =====================================  ==========================================
quantity               here                                   CasADi (``derivation/remus100.py``)
=====================  =====================================  ==========================================
R, T                   product Rz Ry Rx; T = E^-1 with        entries written out
                       omega = E (phi', theta', psi')
M_RB                   [[m I, -m S(r_g)], [m S(r_g), I_o]],   H(r_g)^T diag(m, m, m, I) H(r_g)
                       I_o = I_g - m S(r_g)^2
C_RB(nu) nu            Fossen's m2c(M_RB, nu) times nu         Newton-Euler cross products
C_A(nu_r) nu_r         m2c(M_A, nu_r), Fossen's entries        the products written out
                       scaled by munk_factor
cross-flow             Fossen's strips: w + x q, M -= x dZ     w - x q, M = -x dZ
g(eta)                 Fossen's gvect.m entries               -[f_G + f_B; r_g x f_G + r_b x f_B]
nu_c'                  chain rule on R(phi, theta, psi)^T     R^T v_c' - omega x nu_c
propeller              Piecewise on n > 0 (remus100.m)        max(n, 0) in the advance term
allocation             sympy.solve of the force equations     closed form
5-DOF parameters       derivatives of the force expressions   the formulas of paper_model_parameters
=====================  =====================================  ==========================================

Everything is built lazily and cached. :func:`numeric` lambdifies an expression over
:data:`ARG_NAMES`.
"""
from __future__ import annotations

from functools import lru_cache
from types import SimpleNamespace

import numpy as np
import sympy as sp

from ..remus100 import CROSSFLOW_STRIPS, FORCE_NAMES, REMUS100_PARAMS, STATE_NAMES

__all__ = ["symbols", "ARG_NAMES", "rotation", "euler_rate_matrix", "rigid_body_mass", "added_mass",
           "m2c", "coriolis_rigid_body", "coriolis_rigid_body_velocity_independent", "coriolis_added_mass",
           "damping_matrix", "lift_drag", "crossflow", "restoring", "current", "froude_krylov", "dynamics",
           "actuator_forces", "allocation", "paper_model_parameters", "numeric", "kinetic_energy"]

CURRENT_NAMES = ("c_N", "c_E", "c_D")
CURRENT_RATE_NAMES = ("c_N_dot", "c_E_dot", "c_D_dot")
#: The water's own acceleration (NED): the Froude-Krylov force is rho V times it, at the centre of buoyancy.
CURRENT_ACCELERATION_NAMES = ("c_N_acc", "c_E_acc", "c_D_acc")
TAU_NAMES = tuple(f"tau_{f}" for f in FORCE_NAMES)
ACTUATOR_NAMES = ("n", "delta_r", "delta_s")
DEMAND_NAMES = ("tau_u", "tau_q", "tau_r")
#: Argument order of :func:`numeric` (every symbol of this module).
ARG_NAMES = STATE_NAMES + CURRENT_NAMES + CURRENT_RATE_NAMES + CURRENT_ACCELERATION_NAMES + TAU_NAMES + ACTUATOR_NAMES + DEMAND_NAMES \
    + REMUS100_PARAMS
_SYMS = {n: sp.Symbol(n, real=True) for n in ARG_NAMES}


def symbols():
    """Namespace of the symbols: attributes by name, plus ``state``, ``eta``, ``nu``, ``current``,
    ``current_rate``, ``tau`` (Matrices) and ``p`` (dict of the parameters)."""
    s = SimpleNamespace(**_SYMS)
    s.all = dict(_SYMS)
    s.state = sp.Matrix([_SYMS[n] for n in STATE_NAMES])
    s.eta, s.nu = s.state[0:6, 0], s.state[6:12, 0]
    s.current = sp.Matrix([_SYMS[n] for n in CURRENT_NAMES])
    s.current_rate = sp.Matrix([_SYMS[n] for n in CURRENT_RATE_NAMES])
    s.current_acceleration = sp.Matrix([_SYMS[n] for n in CURRENT_ACCELERATION_NAMES])
    s.tau = sp.Matrix([_SYMS[n] for n in TAU_NAMES])
    s.p = {n: _SYMS[n] for n in REMUS100_PARAMS}
    return s


S = symbols()
P = S.p


def skew(a):
    """S(a) with S(a) b = a x b."""
    return sp.Matrix([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


def Rx(a):
    return sp.Matrix([[1, 0, 0], [0, sp.cos(a), -sp.sin(a)], [0, sp.sin(a), sp.cos(a)]])


def Ry(a):
    return sp.Matrix([[sp.cos(a), 0, sp.sin(a)], [0, 1, 0], [-sp.sin(a), 0, sp.cos(a)]])


def Rz(a):
    return sp.Matrix([[sp.cos(a), -sp.sin(a), 0], [sp.sin(a), sp.cos(a), 0], [0, 0, 1]])


def rotation(phi=S.phi, theta=S.theta, psi=S.psi):
    """Body to NED: R = Rz(psi) Ry(theta) Rx(phi)."""
    return Rz(psi) * Ry(theta) * Rx(phi)


@lru_cache(maxsize=None)
def euler_rate_matrix():
    """T(phi, theta) with (phi', theta', psi') = T omega: the inverse of E, where
    omega = (phi', 0, 0) + Rx^T (0, theta', 0) + Rx^T Ry^T (0, 0, psi')."""
    phi, theta = S.phi, S.theta
    E = sp.Matrix.hstack(sp.Matrix([1, 0, 0]), Rx(phi).T * sp.Matrix([0, 1, 0]),
                         Rx(phi).T * Ry(theta).T * sp.Matrix([0, 0, 1]))
    return sp.simplify(E.inv())


def _vec(*names):
    return sp.Matrix([P[n] for n in names])


def rigid_body_mass():
    """M_RB about the CO from the mass, the inertia about the CG (principal) and r_g."""
    m, rg = P["m"], _vec("x_g", "y_g", "z_g")
    Ig = sp.diag(P["I_x"], P["I_y"], P["I_z"])
    Sg = skew(rg)
    return sp.Matrix(sp.BlockMatrix([[m * sp.eye(3), -m * Sg], [m * Sg, Ig - m * Sg * Sg]]))


def added_mass():
    return -sp.diag(*(P[n] for n in ("X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot")))


def m2c(M, nu):
    """Fossen's C(nu) from a 6x6 inertia matrix (MSS m2c.m):
    ``[[0, -S(M11 v + M12 w)], [-S(M11 v + M12 w), -S(M21 v + M22 w)]]`` after symmetrising M."""
    M = (M + M.T) / 2
    v, w = nu[0:3, 0], nu[3:6, 0]
    a = M[0:3, 0:3] * v + M[0:3, 3:6] * w
    b = M[3:6, 0:3] * v + M[3:6, 3:6] * w
    return sp.Matrix(sp.BlockMatrix([[sp.zeros(3), -skew(a)], [-skew(a), -skew(b)]]))


def coriolis_rigid_body(nu=S.nu):
    return m2c(rigid_body_mass(), nu)


def coriolis_rigid_body_velocity_independent(omega):
    """Fossen's linear-velocity-independent C_RB(omega) (MSS spheroid.m l.46-52): H^T C_CG H."""
    Ig = sp.diag(P["I_x"], P["I_y"], P["I_z"])
    C_cg = sp.Matrix(sp.BlockMatrix([[P["m"] * skew(omega), sp.zeros(3)], [sp.zeros(3), -skew(Ig * omega)]]))
    H = sp.eye(6)
    H[0:3, 3:6] = skew(_vec("x_g", "y_g", "z_g")).T
    return H.T * C_cg * H


#: C_A entries that MSS remus100.m l.204-207 sets to zero (0-based, each with its transpose).
MUNK_ENTRIES = ((4, 2), (4, 0), (5, 0), (5, 1))


def coriolis_added_mass(nu_r):
    C = m2c(added_mass(), nu_r)
    for i, j in MUNK_ENTRIES:
        C[i, j] *= P["munk_factor"]
        C[j, i] *= P["munk_factor"]
    return C


def _speed(nu_r):
    return sp.sqrt(nu_r[0] ** 2 + nu_r[1] ** 2 + nu_r[2] ** 2)


def damping_matrix(nu_r):
    d11 = P["D11"] * sp.exp(-P["D11_decay"] * _speed(nu_r))
    return sp.diag(d11, *(P[f"D{i}{i}"] for i in range(2, 7)))


def lift_drag(nu_r):
    """MSS forceLiftDrag.m / coeffLiftDrag.m (sigma = 0), as written there."""
    alpha = sp.atan2(nu_r[2], nu_r[0])
    CL = P["CL_alpha"] * alpha
    CD = P["CD_0"] + P["CD_induced"] * CL ** 2
    q = sp.Rational(1, 2) * P["rho"] * _speed(nu_r) ** 2 * P["S_hull"]
    F_drag, F_lift = q * CD, q * CL
    return sp.Matrix([sp.cos(alpha) * (-F_drag) - sp.sin(alpha) * (-F_lift), 0,
                      sp.sin(alpha) * (-F_drag) + sp.cos(alpha) * (-F_lift), 0, 0, 0])


def crossflow(nu_r):
    """MSS crossFlowDrag.m as written there (nodes x = -L/2 : L/20 : L/2)."""
    L = P["L_hull"]
    dx = L / CROSSFLOW_STRIPS
    c = sp.Rational(1, 2) * P["rho"] * P["D_hull"] * P["Cd_crossflow"] * dx
    v_r, w_r, q, r = nu_r[1], nu_r[2], nu_r[4], nu_r[5]
    Yh = Zh = Mh = Nh = sp.Integer(0)
    for i in range(CROSSFLOW_STRIPS + 1):
        xL = -L / 2 + i * dx
        U_h = sp.Abs(v_r + xL * r) * (v_r + xL * r)
        U_v = sp.Abs(w_r + xL * q) * (w_r + xL * q)
        Yh, Zh = Yh - c * U_h, Zh - c * U_v
        Mh, Nh = Mh - c * xL * U_v, Nh - c * xL * U_h
    return sp.Matrix([0, Yh, Zh, 0, Mh, Nh])


def restoring(phi=S.phi, theta=S.theta):
    """MSS gvect.m entries with W = m g, B = buoyancy."""
    W, B = P["m"] * P["g"], P["buoyancy"]
    xg, yg, zg, xb, yb, zb = (P[n] for n in ("x_g", "y_g", "z_g", "x_b", "y_b", "z_b"))
    sth, cth, sphi, cphi = sp.sin(theta), sp.cos(theta), sp.sin(phi), sp.cos(phi)
    return sp.Matrix([
        (W - B) * sth,
        -(W - B) * cth * sphi,
        -(W - B) * cth * cphi,
        -(yg * W - yb * B) * cth * cphi + (zg * W - zb * B) * cth * sphi,
        (zg * W - zb * B) * sth + (xg * W - xb * B) * cth * cphi,
        -(xg * W - xb * B) * cth * sphi - (yg * W - yb * B) * sth,
    ])


@lru_cache(maxsize=None)
def current():
    """(nu_c, nu_c'): the body-frame current R^T v_c and its time derivative by the chain rule,
    d/dt R(phi, theta, psi)^T with (phi', theta', psi') = T omega, plus R^T v_c'."""
    Rt = rotation().T
    nu_c = Rt * S.current
    angles = (S.phi, S.theta, S.psi)
    rates = euler_rate_matrix() * S.nu[3:6, 0]
    dRt = sum((Rt.diff(a) * rates[k] for k, a in enumerate(angles)), sp.zeros(3))
    return nu_c, dRt * S.current + Rt * S.current_rate


def relative_velocity():
    nu_c, _ = current()
    return S.nu - sp.Matrix.vstack(nu_c, sp.zeros(3, 1))


def froude_krylov():
    """The pressure gradient that accelerates the water, on the displaced volume: the force
    rho V R^T a_w (rho V = B / g) acting at the centre of buoyancy r_b, so its moment about the CO is
    r_b x force.  Zero in a steady current (a_w = 0), which is where Fossen 2021 leaves it out."""
    f = P["buoyancy"] / P["g"] * rotation().T * S.current_acceleration
    r_b = sp.Matrix([P["x_b"], P["y_b"], P["z_b"]])
    return sp.Matrix.vstack(f, r_b.cross(f))


@lru_cache(maxsize=None)
def dynamics():
    """(M, b, kinematics): M nu' = b and the 6 kinematic rates; forces = ``S.tau``."""
    nu, nu_r = S.nu, relative_velocity()
    _, nu_c_dot = current()
    MRB, MA = rigid_body_mass(), added_mass()
    b = (S.tau + lift_drag(nu_r) + crossflow(nu_r)
         - coriolis_rigid_body(nu) * nu - coriolis_added_mass(nu_r) * nu_r
         - damping_matrix(nu_r) * nu_r - restoring()
         + MA * sp.Matrix.vstack(nu_c_dot, sp.zeros(3, 1))
         + froude_krylov())
    kin = sp.Matrix.vstack(rotation() * nu[0:3, 0], euler_rate_matrix() * nu[3:6, 0])
    return MRB + MA, b, kin


def kinetic_energy():
    M = rigid_body_mass() + added_mass()
    return (S.nu.T * M * S.nu)[0, 0] / 2


# --- actuators ----------------------------------------------------------------------------------

def _propeller(n_rpm, U):
    """(X_prop, K_prop) of MSS remus100.m l.167-177 with V_a = wake_factor U."""
    n_p = n_rpm / 60
    D, rho = P["D_prop"], P["rho"]
    Va = P["wake_factor"] * U
    fwd_X = rho * D ** 4 * (P["KT_0"] * sp.Abs(n_p) * n_p
                            + (P["KT_max"] - P["KT_0"]) / P["J_max"] * (Va / D) * sp.Abs(n_p))
    fwd_K = rho * D ** 5 * (P["KQ_0"] * sp.Abs(n_p) * n_p
                            + (P["KQ_max"] - P["KQ_0"]) / P["J_max"] * (Va / D) * sp.Abs(n_p))
    X = sp.Piecewise((fwd_X, n_p > 0), (rho * D ** 4 * P["KT_0"] * sp.Abs(n_p) * n_p, True))
    K = sp.Piecewise((fwd_K, n_p > 0), (rho * D ** 5 * P["KQ_0"] * sp.Abs(n_p) * n_p, True))
    return X, K


def _fins(delta_r, delta_s, U_rh2, U_rv2):
    """(X_r, X_s, Y_r, Z_s) of MSS remus100.m l.236-243."""
    half = sp.Rational(1, 2) * P["rho"]
    X_r = -half * U_rh2 * P["A_rudder"] * P["CL_rudder"] * delta_r ** 2
    X_s = -half * U_rv2 * P["A_stern"] * P["CL_stern"] * delta_s ** 2
    Y_r = -half * U_rh2 * P["A_rudder"] * P["CL_rudder"] * delta_r
    Z_s = -half * U_rv2 * P["A_stern"] * P["CL_stern"] * delta_s
    return X_r, X_s, Y_r, Z_s


def actuator_forces(n=S.n, delta_r=S.delta_r, delta_s=S.delta_s, nu_r=None):
    """MSS remus100.m l.245-252: (1 - t) X_prop + X_r + X_s, Y_r, Z_s, K_prop/10, -x_s Z_s, x_r Y_r."""
    nu_r = S.nu if nu_r is None else nu_r
    X_prop, K_prop = _propeller(n, _speed(nu_r))
    X_r, X_s, Y_r, Z_s = _fins(delta_r, delta_s, nu_r[0] ** 2 + nu_r[1] ** 2, nu_r[0] ** 2 + nu_r[2] ** 2)
    return sp.Matrix([(1 - P["t_prop"]) * X_prop + X_r + X_s, Y_r, Z_s, P["K_prop_scale"] * K_prop,
                      -P["x_stern"] * Z_s, P["x_rudder"] * Y_r])


@lru_cache(maxsize=None)
def allocation():
    """(n [rpm], delta_s, delta_r) solving the actuator equations for (X, M, N) = (tau_u, tau_q, tau_r).

    The fin equations are solved with the speeds floored at U_alloc_min (docs/remus100.md §5); the
    surge equation for the propeller speed, with the fins' drag at the actual speed, by solving
    the quadratic of the forward branch (larger root) where it is real, else the reversing branch.
    """
    nu_r = S.nu
    u, v, w = nu_r[0], nu_r[1], nu_r[2]
    floor = P["U_alloc_min"] ** 2
    dr, ds, n_s = sp.symbols("delta_r_a delta_s_a n_a", real=True)
    _, _, Y_f, Z_f = _fins(dr, ds, sp.Max(u ** 2 + v ** 2, floor), sp.Max(u ** 2 + w ** 2, floor))
    delta_r = sp.solve(sp.Eq(P["x_rudder"] * Y_f, S.tau_r), dr)[0]
    delta_s = sp.solve(sp.Eq(-P["x_stern"] * Z_f, S.tau_q), ds)[0]
    X_r, X_s, _, _ = _fins(delta_r, delta_s, u ** 2 + v ** 2, u ** 2 + w ** 2)
    thrust = (S.tau_u - X_r - X_s) / (1 - P["t_prop"])
    T_p = sp.Symbol("T_p", real=True)  # the propeller thrust needed, substituted at the end
    D, rho, U = P["D_prop"], P["rho"], _speed(nu_r)
    Va = P["wake_factor"] * U
    forward_thrust = rho * D ** 4 * (P["KT_0"] * n_s ** 2 + (P["KT_max"] - P["KT_0"]) / P["J_max"] * (Va / D) * n_s)
    roots = sp.solve(sp.Eq(forward_thrust, T_p), n_s)
    reverse_roots = sp.solve(sp.Eq(rho * D ** 4 * P["KT_0"] * (-n_s ** 2), T_p), n_s)
    # which root is which does not change over the parameter space (a > 0, square roots >= 0):
    # read it off at the documented parameters, a forward-moving state and a thrust demand
    from ..remus100_parameters import values
    probe = {P[k]: val for k, val in values().items()}
    probe.update({S.u: 1.5, S.v: 0.1, S.w: -0.1, T_p: 5.0})
    forward = max(roots, key=lambda e: float(sp.re(e.subs(probe))))
    probe[T_p] = -50.0
    reverse = min(reverse_roots, key=lambda e: float(sp.re(e.subs(probe))))
    c2, c1, c0 = sp.Poly(forward_thrust - T_p, n_s).all_coeffs()
    disc = c1 ** 2 - 4 * c2 * c0  # the forward roots are real where this is >= 0
    forward, reverse, disc = (e.subs(T_p, thrust) for e in (forward, reverse, disc))
    n_rps = sp.Piecewise((forward, disc >= 0), (reverse, True))
    return 60 * n_rps, delta_s, delta_r


# --- the paper's 5-DOF parameters -----------------------------------------------------------

@lru_cache(maxsize=None)
def _paper_parameter_expressions():
    """Expressions (in the parameters and U0) of the paper's 5-DOF parameters, by differentiation."""
    U0, x = sp.symbols("U0 x_pos", positive=True)
    MRB = rigid_body_mass()
    M = MRB + added_mass()

    def nu_with(**k):
        base = dict(u=0, v=0, w=0, p=0, q=0, r=0)
        base.update(k)
        return sp.Matrix([base[c] for c in "uvwpqr"])

    def force(i, nu_r, linear=True, quadratic=True):
        total = sp.zeros(6, 1)
        if linear:
            total -= damping_matrix(nu_r) * nu_r
        if quadratic:
            total += lift_drag(nu_r) + crossflow(nu_r)
        return total[i]

    # surge: the linear damping's secant at U0, the lift/drag force's second derivative
    X_u = -force(0, nu_with(u=U0), quadratic=False) / U0
    X_uu = -sp.diff(force(0, nu_with(u=x), linear=False), x, 2) / 2
    # sway, heave (at forward speed U0), pitch, yaw: slopes at zero and the cross-flow curvature
    Y_v = -sp.diff(force(1, nu_with(u=U0, v=x)), x).subs(x, 0)
    Y_vv = -sp.diff(force(1, nu_with(v=x), linear=False), x, 2) / 2
    Z_w = -sp.diff(force(2, nu_with(u=U0, w=x)), x).subs(x, 0)
    Z_ww = -sp.diff(crossflow(nu_with(w=x))[2], x, 2) / 2
    M_q = -sp.diff(force(4, nu_with(q=x), quadratic=False), x)
    M_qq = -sp.diff(force(4, nu_with(q=x), linear=False), x, 2) / 2
    N_r = -sp.diff(force(5, nu_with(r=x), quadratic=False), x)
    N_rr = -sp.diff(force(5, nu_with(r=x), linear=False), x, 2) / 2
    W_GM = sp.diff(restoring(0, S.theta)[4], S.theta).subs(S.theta, 0)
    out = dict(m11=M[0, 0], m22=M[1, 1], m33=M[2, 2], m55=M[4, 4], m66=M[5, 5],
               X_u=X_u, X_uu=X_uu, Y_v=Y_v, Y_vv=Y_vv, Z_w=Z_w, Z_ww=Z_ww,
               M_q=M_q, M_qq=M_qq, N_r=N_r, N_rr=N_rr, W_GM=W_GM, m=MRB[0, 0])
    return U0, out


def paper_model_parameters(params_numeric, speed):
    """The paper's 5-DOF parameters evaluated for numeric parameters at forward speed ``speed``."""
    U0, exprs = _paper_parameter_expressions()
    args = [U0] + [P[n] for n in REMUS100_PARAMS]
    values = [float(speed)] + [float(params_numeric[n]) for n in REMUS100_PARAMS]
    return {k: float(_lambdified(e, tuple(args))(*values)) for k, e in exprs.items()}


@lru_cache(maxsize=None)
def _lambdified(expr, args):
    return sp.lambdify(args, expr, modules="math")


def numeric(expr):
    """Lambdify ``expr`` (scalar or Matrix) over :data:`ARG_NAMES`: ``f(point)`` with ``point`` a
    dict name -> float (missing names are 0); Matrices come back as NumPy arrays."""
    args = [_SYMS[n] for n in ARG_NAMES]
    fn = sp.lambdify(args, expr, modules="numpy", cse=True)

    def call(point):
        return np.array(fn(*(float(point.get(n, 0.0)) for n in ARG_NAMES)), dtype=float)
    return call

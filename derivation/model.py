"""CasADi model of the 5-DOF underactuated AUV (paper Eq. 3-4; docs/model.md §2-3).

All functions take and return CasADi SX expressions; vehicle parameters are
symbols (run-time inputs of the generated code), never numbers.
"""

from __future__ import annotations

import casadi as ca


def rotation(theta, psi):
    """R = Rz(psi) Ry(theta), body to earth (docs/model.md §2).

    The paper's J of Eq. (1) is the transpose of this map (see docs/errata.md);
    Eq. (3) and Eq. (6) use it consistently as R and R^T.
    """
    ct, st = ca.cos(theta), ca.sin(theta)
    cp, sp = ca.cos(psi), ca.sin(psi)
    return ca.vertcat(
        ca.horzcat(cp * ct, -sp, cp * st),
        ca.horzcat(sp * ct, cp, sp * st),
        ca.horzcat(-st, 0, ct),
    )


def kinematics(theta, psi, nu):
    """Eq. (3): derivatives of (x, y, z, theta, psi) given nu = (u, v, w, q, r)."""
    u, v, w, q, r = (nu[i] for i in range(5))
    p_dot = ca.mtimes(rotation(theta, psi), ca.vertcat(u, v, w))
    return ca.vertcat(p_dot, q, r / ca.cos(theta))


def damping(vehicle, nu):
    """Diagonal damping d11, d22, d33, d55, d66 of Eq. (4) (docs/model.md §3)."""
    u, v, w, q, r = (nu[i] for i in range(5))
    return (
        vehicle["X_u"] + vehicle["X_uu"] * ca.fabs(u),
        vehicle["Y_v"] + vehicle["Y_vv"] * ca.fabs(v),
        vehicle["Z_w"] + vehicle["Z_ww"] * ca.fabs(w),
        vehicle["M_q"] + vehicle["M_qq"] * ca.fabs(q),
        vehicle["N_r"] + vehicle["N_rr"] * ca.fabs(r),
    )


def coriolis_restoring(vehicle, theta, nu):
    """The unforced parts of Eq. (4) times m_ii^-1: (f_u, f_v, f_w, f_q, f_r).

    f_u, f_q and f_r are Eq. (30) of the control law.
    """
    u, v, w, q, r = (nu[i] for i in range(5))
    m11, m22, m33 = vehicle["m11"], vehicle["m22"], vehicle["m33"]
    m55, m66 = vehicle["m55"], vehicle["m66"]
    d11, d22, d33, d55, d66 = damping(vehicle, nu)
    return (
        (m22 * v * r - m33 * w * q - d11 * u) / m11,
        (-m11 * u * r - d22 * v) / m22,
        (m11 * u * q - d33 * w) / m33,
        ((m33 - m11) * u * w - d55 * q - vehicle["W_GM"] * ca.sin(theta)) / m55,
        ((m11 - m22) * u * v - d66 * r) / m66,
    )


def dynamics(vehicle, theta, nu, tau, force):
    """Eq. (4): nu' given the inputs tau = (tau_u, tau_q, tau_r) and the
    external forces ``force`` on (u, v, w, q, r) (disturbances, or their
    estimates in the controller's model)."""
    f = coriolis_restoring(vehicle, theta, nu)
    mass = (vehicle["m11"], vehicle["m22"], vehicle["m33"], vehicle["m55"], vehicle["m66"])
    actuation = (tau[0], 0, 0, tau[1], tau[2])
    return ca.vertcat(*(f[i] + (actuation[i] + force[i]) / mass[i] for i in range(5)))


def current_in_body(theta, psi, current):
    """The earth-frame current (north, east, down) in the body frame: R^T v_c."""
    return ca.mtimes(rotation(theta, psi).T, current)


def dynamics_in_current(vehicle, theta, psi, nu, tau, force, current, current_rate, current_acceleration):
    """Eq. (4) in a current: nu' given the absolute velocity nu (docs/environment.md §1).

    The hydrodynamic terms (damping, and the Coriolis terms of Eq. 4, which for
    this diagonal model hold the added mass) act on the relative velocity
    nu_r = nu - nu_c, nu_c = (R^T v_c, 0, 0) for an irrotational current v_c
    given in the earth frame.  Written on nu_r, the rigid-body terms of an
    inertial model (Fossen 2021, Sec. 10.3 and Property 8.1) differ from those
    on nu by the rate of the current along the vehicle's path, m a_c with
    a_c = R^T v_c', which enters as a force -m a_c on surge, sway and heave
    (m: the rigid-body mass).  The pressure gradient that accelerates the water
    pushes the hull too (the Froude-Krylov force rho V a_w, a_w = R^T times the
    water's own acceleration), m a_w for this neutrally buoyant vehicle (the
    paper's model has no net weight, rho V = m): the force m (a_w - a_c), exactly
    zero for a current uniform in space, whose rate is its acceleration.  Then
    nu' = nu_r' + nu_c', with nu_c' the time derivative of R^T v_c along the
    turning vehicle (theta' = q, psi' = r / cos(theta)) and the current's own
    rate.  With v_c = 0 and v_c' = 0 every added term is an exact zero: the
    result is Eq. (4) bit for bit.
    """
    u, v, w, q, r = (nu[i] for i in range(5))
    nu_c = current_in_body(theta, psi, current)
    nu_r = ca.vertcat(u - nu_c[0], v - nu_c[1], w - nu_c[2], q, r)
    a_c = ca.mtimes(rotation(theta, psi).T, current_rate)
    a_w = ca.mtimes(rotation(theta, psi).T, current_acceleration)
    # -m a_c of the rigid body on nu_r, +rho V a_w = m a_w of the pressure gradient (Froude-Krylov)
    water = ca.vertcat(*(vehicle["m"] * (a_c[i] - a_w[i]) for i in range(3)), 0, 0)
    force_r = ca.vertcat(*(force[i] - water[i] for i in range(5)))
    nu_r_dot = dynamics(vehicle, theta, nu_r, tau, force_r)
    angles = ca.vertcat(theta, psi)
    angle_rates = ca.vertcat(q, r / ca.cos(theta))
    turning = ca.jtimes(current_in_body(angles[0], angles[1], current), angles, angle_rates)
    # nu_c' = d(R^T)/dt v_c + R^T v_c'; the angular current is zero (irrotational)
    nu_c_dot = ca.vertcat(turning + a_c, 0, 0)
    return nu_r_dot + nu_c_dot, nu_c, nu_r

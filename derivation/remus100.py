"""CasADi model of the REMUS 100 AUV: a six-DOF plant with its propeller, rudder and stern planes.

The model is Fossen's REMUS 100 (MSS toolbox, ``CRAFT/AUV/models/remus100.m``, with the helper
functions it calls; Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd ed.,
2021, Ch. 8), with the departures listed in docs/remus100.md §2. Every number is a run-time
parameter: the functions take a mapping ``params`` from the names of :data:`REMUS100_PARAMS` to
CasADi SX (or DM) and bake in no number except exact constants (1/2, the strip count of the
cross-flow integral). The values, units and sources are in ``derivation/remus100_parameters.py``.
The SymPy twin, derived independently from the definitions, is ``derivation/symbolic/remus100.py``.

Conventions (docs/remus100.md §1)
---------------------------------
* NED earth frame, body frame x forward, y starboard, z down, origin CO at the centre of
  buoyancy (the hull's centre), zyx Euler angles ``(phi, theta, psi)``.
* State ``(x, y, z, phi, theta, psi, u, v, w, p, q, r)`` (:data:`STATE_NAMES`): ``nu`` is the
  velocity of the hull over the ground, in body axes.
* Current: ``nu_c_earth`` is the water's velocity over the ground in NED axes, ``nu_c_earth_dot``
  its time derivative (a current uniform in space, irrotational). The body-frame current is
  ``nu_c = R^T nu_c_earth`` and the relative velocity ``nu_r = nu - (nu_c, 0, 0, 0)``.
* Forces ``(X, Y, Z, K, M, N)`` (:data:`FORCE_NAMES`) in body axes about the CO.
* Actuators: ``n`` propeller shaft speed in rpm; ``delta_r`` rudder and ``delta_s`` stern-plane
  angles in rad. Positive ``delta_r`` gives a positive yaw moment (the bow turns to starboard),
  positive ``delta_s`` a negative pitch moment (nose down), as in Fossen's model.

The equations of motion (docs/remus100.md §3)::

    M_RB nu' + C_RB(nu) nu + M_A nu_r' + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta)
        = tau_liftdrag(nu_r) + tau_crossflow(nu_r) + forces

with ``nu_r' = nu' - nu_c'``, ``nu_c' = R^T nu_c_earth_dot - omega x nu_c``.  The rigid-body terms
take the velocity over the ground; with a current constant in NED axes this equals Fossen's
relative form ``M_RB nu_r' + C_RB(nu_r) nu_r`` exactly (Fossen 2021, Property 8.1), and with a
time-varying current it keeps the term ``M_RB (R^T nu_c_earth_dot, 0)`` that the relative form
drops.
"""

from __future__ import annotations

import math

import casadi as ca

from .layout import (  # noqa: F401 (re-exported)
    REMUS100_ACTUATOR_NAMES,
    REMUS100_ACTUATOR_PARAMS,
    REMUS100_FORCE_NAMES,
    REMUS100_PARAMS,
    REMUS100_PLANT_STATES,
)

#: The plant state, the force components, the actuator commands (in the order :func:`allocation`
#: returns them), the run-time parameters and the actuator limits and dynamics: the names live in
#: ``derivation.layout`` (the REMUS 100 family's layouts are built from them); values, units and
#: sources in ``derivation.remus100_parameters``.
STATE_NAMES = REMUS100_PLANT_STATES
FORCE_NAMES = REMUS100_FORCE_NAMES
ACTUATOR_NAMES = REMUS100_ACTUATOR_NAMES
#: Strips of the cross-flow drag integral: Fossen's crossFlowDrag.m sums ``STRIPS + 1`` nodes
#: ``x = -L/2 + k L / STRIPS``, each with the weight ``L / STRIPS`` (docs/remus100.md §3.6).
CROSSFLOW_STRIPS = 20


def named(vector, names=REMUS100_PARAMS):
    """The entries of ``vector`` as a dict ``name -> entry`` (``names`` in vector order)."""
    if vector.numel() != len(names):
        raise ValueError(f"expected {len(names)} entries, got {vector.numel()}")
    return {n: vector[i] for i, n in enumerate(names)}


def symbols(prefix=""):
    """A fresh SX symbol for every parameter: ``(p, params)`` with ``params = named(p)``."""
    p = ca.SX.sym(f"{prefix}p", len(REMUS100_PARAMS))
    return p, named(p)


def _col(entries):
    return ca.vertcat(*entries)


def _split(nu):
    return nu[0:3], nu[3:6]


# --- kinematics ------------------------------------------------------------------------------

def rotation(phi, theta, psi):
    """R = Rz(psi) Ry(theta) Rx(phi), body to NED, entries written out (as MSS Rzyx.m)."""
    cf, sf = ca.cos(phi), ca.sin(phi)
    ct, st = ca.cos(theta), ca.sin(theta)
    cp, sp = ca.cos(psi), ca.sin(psi)
    return ca.vertcat(
        ca.horzcat(cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st),
        ca.horzcat(sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf),
        ca.horzcat(-st, ct * sf, ct * cf),
    )


def euler_rates(phi, theta, omega):
    """(phi', theta', psi') = T(phi, theta) (p, q, r) (as MSS Tzyx.m), singular at cos theta = 0."""
    p, q, r = omega[0], omega[1], omega[2]
    cf, sf = ca.cos(phi), ca.sin(phi)
    ct, tt = ca.cos(theta), ca.tan(theta)
    return _col((p + (sf * q + cf * r) * tt, cf * q - sf * r, (sf * q + cf * r) / ct))


def current_body(state, nu_c_earth, nu_c_earth_dot):
    """Body-frame current ``nu_c = R^T v_c`` (3) and its time derivative along the motion (3).

    ``d/dt (R^T v_c) = R^T v_c' - omega x (R^T v_c)``, since ``R' = R S(omega)``.
    """
    R = rotation(state[3], state[4], state[5])
    nu_c = ca.mtimes(R.T, nu_c_earth)
    omega = state[9:12]
    return nu_c, ca.mtimes(R.T, nu_c_earth_dot) - ca.cross(omega, nu_c)


def relative_velocity(state, nu_c_earth):
    """``nu_r = nu - (R^T nu_c_earth, 0, 0, 0)`` (6): the velocity through the water."""
    R = rotation(state[3], state[4], state[5])
    return state[6:12] - ca.vertcat(ca.mtimes(R.T, nu_c_earth), ca.DM.zeros(3))


# --- inertia ---------------------------------------------------------------------------------

def _skew(a):
    return ca.vertcat(
        ca.horzcat(0, -a[2], a[1]),
        ca.horzcat(a[2], 0, -a[0]),
        ca.horzcat(-a[1], a[0], 0),
    )


def cg(params):
    return _col((params["x_g"], params["y_g"], params["z_g"]))


def cb(params):
    return _col((params["x_b"], params["y_b"], params["z_b"]))


def rigid_body_mass(params):
    """M_RB about the CO: the CG matrix diag(m, m, m, I_x, I_y, I_z) moved by H(r_g).

    ``M_RB = H^T M_CG H`` with ``H = [[I, S(r_g)^T], [0, I]]`` (MSS Hmtrx.m, as spheroid.m
    l.45-51 does it); the inertia about the CG is principal in body axes.
    """
    m = params["m"]
    M_cg = ca.diag(_col((m, m, m, params["I_x"], params["I_y"], params["I_z"])))
    H = ca.SX.eye(6)
    H[0:3, 3:6] = _skew(cg(params)).T
    return ca.mtimes([H.T, M_cg, H])


def added_mass(params):
    """M_A = -diag(X_udot, Y_vdot, Z_wdot, K_pdot, M_qdot, N_rdot) (MSS imlay61.m: diagonal at the CO)."""
    return -ca.diag(_col(tuple(params[n] for n in ("X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot"))))


def mass_matrix(params):
    """M = M_RB + M_A (6x6)."""
    return rigid_body_mass(params) + added_mass(params)


def inertia_about_co(params):
    """I_o = I_g - m S(r_g)^2 (parallel axes), the rotational block of M_RB."""
    return rigid_body_mass(params)[3:6, 3:6]


def rigid_body_coriolis(params, nu):
    """C_RB(nu) nu (6) by Newton-Euler about the CO (the products before they are factored into a matrix).

    Force ``m (omega x v + omega x (omega x r_g))``, moment ``m r_g x (omega x v) + omega x I_o omega``.
    """
    v, omega = _split(nu)
    m, r_g = params["m"], cg(params)
    force = m * (ca.cross(omega, v) + ca.cross(omega, ca.cross(omega, r_g)))
    moment = m * ca.cross(r_g, ca.cross(omega, v)) + ca.cross(omega, ca.mtimes(inertia_about_co(params), omega))
    return ca.vertcat(force, moment)


def added_mass_coriolis(params, nu_r):
    """C_A(nu_r) nu_r (6) for the diagonal M_A, with Fossen's zeroed couplings scaled by ``munk_factor``.

    Written out from the Kirchhoff form ``[omega x (A_v v); v x (A_v v) + omega x (A_w omega)]``
    with ``A = -diag(X_udot, ...)``. MSS remus100.m zeroes the entries (1,5), (1,6), (2,6), (3,5)
    of C_A and their transposes (the surge, sway and heave couplings to q, r and the Munk moments
    in pitch and yaw); here each of those terms is multiplied by ``munk_factor`` (0: Fossen;
    1: the full ideal-fluid C_A).
    """
    u, v, w, p, q, r = (nu_r[i] for i in range(6))
    A1, A2, A3, A4, A5, A6 = (-params[n] for n in ("X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot"))
    c = params["munk_factor"]
    return _col((
        c * (A3 * w * q - A2 * v * r),
        c * A1 * u * r - A3 * w * p,
        A2 * v * p - c * A1 * u * q,
        (A3 - A2) * v * w + (A6 - A5) * q * r,
        c * (A1 - A3) * u * w + (A4 - A6) * r * p,
        c * (A2 - A1) * u * v + (A5 - A4) * p * q,
    ))


# --- hydrodynamic and hydrostatic loads ------------------------------------------------------

def speed(nu_r):
    """Speed through the water ``U_r = |(u_r, v_r, w_r)|``.

    At rest (where the REMUS's runs start) the value is 0 by a branch of its own, whose derivative
    is 0: sqrt's is infinite there, and the forward sensitivities (derivation/sensitivity.py) would
    take 0 times it, NaN.  |.| has no derivative at 0; 0 is its central one (the mean of the
    one-sided slopes along any direction), which is what central differences of the loads give
    (``U_r^2`` and ``U_r u_r`` are differentiable there with derivative 0; the propeller's advance
    term, linear in ``U_r``, has central difference 0); elsewhere value and derivative are sqrt's,
    bit for bit.
    """
    squared = nu_r[0] ** 2 + nu_r[1] ** 2 + nu_r[2] ** 2
    return ca.if_else(squared > 0, ca.sqrt(squared), 0)


def linear_damping(params, nu_r):
    """D(nu_r) nu_r (6): diag(D11 exp(-D11_decay U_r), D22, ..., D66) nu_r (MSS Dmtrx.m, remus100.m)."""
    d = [params["D11"] * ca.exp(-params["D11_decay"] * speed(nu_r))]
    d += [params[f"D{i}{i}"] for i in range(2, 7)]
    return _col(tuple(d[i] * nu_r[i] for i in range(6)))


def lift_drag(params, nu_r):
    """Hull lift and drag in the vertical plane (6) (MSS forceLiftDrag.m, coeffLiftDrag.m).

    ``alpha = atan2(w_r, u_r)`` (0 at rest), ``C_L = CL_alpha alpha``, ``C_D = CD_0 + CD_induced C_L^2``,
    forces ``1/2 rho U_r^2 S_hull C`` in flow axes turned into body axes; no moment. Written for
    forward motion (u_r > 0), as Fossen's.
    """
    u, w = nu_r[0], nu_r[2]
    # atan2(0, 0) = 0 by a branch whose derivative is 0 (atan2's is 0/0 there); the forces vanish with U_r^2
    alpha = ca.if_else(u ** 2 + w ** 2 > 0, ca.atan2(w, u), 0)
    CL = params["CL_alpha"] * alpha
    CD = params["CD_0"] + params["CD_induced"] * CL ** 2
    dyn = 0.5 * params["rho"] * speed(nu_r) ** 2 * params["S_hull"]
    drag, lift = dyn * CD, dyn * CL
    c_a, s_a = ca.cos(alpha), ca.sin(alpha)
    return _col((-c_a * drag + s_a * lift, 0, -s_a * drag - c_a * lift, 0, 0, 0))


def crossflow(params, nu_r):
    """Cross-flow drag by strip theory (6): sway, heave, pitch and yaw (MSS crossFlowDrag.m).

    At each node ``x`` the strip moves through the water with ``v_r + x r`` sideways and
    ``w_r - x q`` downwards (``omega x (x, 0, 0)``) and feels the drag
    ``-1/2 rho D_hull Cd_crossflow |.| (.) dx``, which acts at ``(x, 0, 0)``: ``N = x Y``,
    ``M = -x Z``. (Fossen writes ``w_r + x q`` and ``M = +x Z`` per strip; over the nodes,
    symmetric about the CO, the sums are the same.)
    """
    v, w, q, r = nu_r[1], nu_r[2], nu_r[4], nu_r[5]
    L = params["L_hull"]
    dx = L / CROSSFLOW_STRIPS
    k = 0.5 * params["rho"] * params["D_hull"] * params["Cd_crossflow"] * dx
    Y = Z = M = N = 0
    for i in range(CROSSFLOW_STRIPS + 1):
        x = -L / 2 + i * dx
        side, down = v + x * r, w - x * q
        dY, dZ = -k * ca.fabs(side) * side, -k * ca.fabs(down) * down
        Y, Z, M, N = Y + dY, Z + dZ, M - x * dZ, N + x * dY
    return _col((0, Y, Z, 0, M, N))


def restoring(params, phi, theta):
    """g(eta) (6), the restoring vector as it stands on the left-hand side (MSS gRvect.m, gvect.m).

    Weight ``m g`` down at the CG and buoyancy up at the CB, in body axes:
    ``g = -[f_G + f_B; r_g x f_G + r_b x f_B]``.
    """
    down = _col((-ca.sin(theta), ca.cos(theta) * ca.sin(phi), ca.cos(theta) * ca.cos(phi)))  # R^T e_z
    f_G = params["m"] * params["g"] * down
    f_B = -params["buoyancy"] * down
    return -ca.vertcat(f_G + f_B, ca.cross(cg(params), f_G) + ca.cross(cb(params), f_B))


def hydrodynamic_loads(params, nu_r):
    """Every velocity-dependent hydrodynamic load except added mass, as an applied force (6)."""
    return lift_drag(params, nu_r) + crossflow(params, nu_r) - linear_damping(params, nu_r)


# --- the plant ---------------------------------------------------------------------------------

def froude_krylov(state, water_acceleration, params):
    """The force and moment about the CO (6) of the pressure gradient that accelerates the water:
    ``rho V R^T a_w`` at the centre of buoyancy (Fossen 2021 drops it for a constant current, where
    ``a_w = 0``), with ``rho V = buoyancy / g``; ``a_w`` is the water's own acceleration, earth frame."""
    R = rotation(state[3], state[4], state[5])
    force = params["buoyancy"] / params["g"] * ca.mtimes(R.T, water_acceleration)
    r_b = ca.vertcat(params["x_b"], params["y_b"], params["z_b"])
    return ca.vertcat(force, ca.cross(r_b, force))


def dynamics(state, nu_c_earth, nu_c_earth_dot, forces, params, water_acceleration=None):
    """``(M, b)`` with ``M nu' = b``: the mass matrix and every other term of the momentum balance.

    ``water_acceleration`` (3, earth frame): the water's own acceleration, for the Froude-Krylov force
    (:func:`froude_krylov`); None: none (a steady current)."""
    nu = state[6:12]
    nu_c, nu_c_dot = current_body(state, nu_c_earth, nu_c_earth_dot)
    nu_r = nu - ca.vertcat(nu_c, ca.DM.zeros(3))
    MA = added_mass(params)
    b = (forces + hydrodynamic_loads(params, nu_r)
         - rigid_body_coriolis(params, nu) - added_mass_coriolis(params, nu_r)
         - restoring(params, state[3], state[4])
         + ca.mtimes(MA, ca.vertcat(nu_c_dot, ca.DM.zeros(3))))
    if water_acceleration is not None:
        b = b + froude_krylov(state, water_acceleration, params)
    return mass_matrix(params), b


def rhs(state, nu_c_earth, nu_c_earth_dot, forces, params, water_acceleration=None):
    """The plant's right-hand side ``state' `` (12).

    Parameters
    ----------
    state : SX (12)
        ``(x, y, z, phi, theta, psi, u, v, w, p, q, r)``.
    nu_c_earth, nu_c_earth_dot : SX (3)
        Current velocity over the ground in NED axes and its time derivative (zero: no current;
        the model is then exactly the current-free one).
    forces : SX (6)
        Generalised forces in body axes about the CO: the ideal inputs ``(tau_u, 0, 0, 0, tau_q,
        tau_r)``, or :func:`actuator_forces`, plus any disturbance.
    params : mapping
        Name -> SX for every name of :data:`REMUS100_PARAMS`.
    water_acceleration : SX (3), optional
        The water's own acceleration in NED axes (the Froude-Krylov force, :func:`froude_krylov`).
    """
    M, b = dynamics(state, nu_c_earth, nu_c_earth_dot, forces, params, water_acceleration)
    phi, theta, psi = state[3], state[4], state[5]
    v, omega = _split(state[6:12])
    return ca.vertcat(
        ca.mtimes(rotation(phi, theta, psi), v),
        euler_rates(phi, theta, omega),
        ca.solve(M, b),
    )


def ideal_forces(tau_u, tau_q, tau_r):
    """The ideal inputs as generalised forces: ``(tau_u, 0, 0, 0, tau_q, tau_r)`` (X, M, N)."""
    return _col((tau_u, 0, 0, 0, tau_q, tau_r))


def kinetic_energy(state, params):
    """``1/2 nu^T (M_RB + M_A) nu`` (no current)."""
    nu = state[6:12]
    return 0.5 * ca.mtimes([nu.T, mass_matrix(params), nu])


# --- actuators -----------------------------------------------------------------------------------

def propeller(n, nu_r, params):
    """Propeller thrust and shaft torque ``(T, Q)`` at ``n`` rpm (MSS remus100.m).

    ``K_T = KT_0 + (KT_max - KT_0) J / J_max`` (and K_Q likewise) with ``J = V_a / (n D)``,
    ``V_a = wake_factor U_r``, for ``n > 0``; ``K_T = KT_0`` for ``n <= 0`` (reversing). Thrust
    ``rho D^4 K_T |n| n`` with ``n`` in rev/s.
    """
    n_s = n / 60
    D, rho = params["D_prop"], params["rho"]
    advance = params["wake_factor"] * speed(nu_r) / D * ca.fmax(n_s, 0)  # V_a / D |n| for n > 0
    T = rho * D ** 4 * (params["KT_0"] * ca.fabs(n_s) * n_s
                        + (params["KT_max"] - params["KT_0"]) / params["J_max"] * advance)
    Q = rho * D ** 5 * (params["KQ_0"] * ca.fabs(n_s) * n_s
                        + (params["KQ_max"] - params["KQ_0"]) / params["J_max"] * advance)
    return T, Q


def fin_lift_gains(nu_r, params):
    """``(k_r, k_s)``: rudder side force ``Y = -k_r delta_r`` and stern-plane heave force ``Z = -k_s delta_s``.

    ``k = 1/2 rho U^2 A C_L`` with the horizontal-plane speed ``U^2 = u_r^2 + v_r^2`` for the
    rudder and the vertical-plane ``u_r^2 + w_r^2`` for the stern planes (MSS remus100.m).
    """
    u, v, w = nu_r[0], nu_r[1], nu_r[2]
    half_rho = 0.5 * params["rho"]
    k_r = half_rho * (u ** 2 + v ** 2) * params["A_rudder"] * params["CL_rudder"]
    k_s = half_rho * (u ** 2 + w ** 2) * params["A_stern"] * params["CL_stern"]
    return k_r, k_s


def actuator_forces(n, delta_r, delta_s, nu_r, params):
    """Generalised forces (6) of the propeller, the rudder and the stern planes.

    Propeller: thrust ``(1 - t_prop) T`` along x, roll moment ``K_prop_scale Q`` (Fossen scales
    the shaft torque by 1/10 "to match experimental results"). Fins: lift ``-k delta`` normal to
    the fin, drag ``-k delta^2`` along x, acting at ``(x_rudder, 0, 0)`` and ``(x_stern, 0, 0)``
    so that each fin moment comes with its side force: ``N = x_rudder Y``, ``M = -x_stern Z``.
    Everything grows with the speed through the water. ``nu_r``: (u_r, v_r, w_r, ...).
    """
    T, Q = propeller(n, nu_r, params)
    k_r, k_s = fin_lift_gains(nu_r, params)
    rudder = _col((-k_r * delta_r ** 2, -k_r * delta_r, 0))
    stern = _col((-k_s * delta_s ** 2, 0, -k_s * delta_s))
    at_r = _col((params["x_rudder"], 0, 0))
    at_s = _col((params["x_stern"], 0, 0))
    prop = _col(((1 - params["t_prop"]) * T, 0, 0, params["K_prop_scale"] * Q, 0, 0))
    return prop + ca.vertcat(rudder + stern, ca.cross(at_r, rudder) + ca.cross(at_s, stern))


def allocation(tau_u, tau_q, tau_r, nu_r, params):
    """Actuator commands ``(n, delta_s, delta_r)`` that produce the demand ``(X, M, N) = (tau_u, tau_q, tau_r)``.

    The exact inverse of :func:`actuator_forces` in those three components at the current
    relative velocity, unsaturated (docs/remus100.md §5):

    * ``delta_r = tau_r / (-x_rudder k_r)``, ``delta_s = tau_q / (x_stern k_s)``, the fin gains
      taken at ``max(U^2, U_alloc_min^2)``: above the floor exact, below it the fins produce
      ``(U / U_alloc_min)^2`` of the demand instead of growing without bound as ``U -> 0``;
    * the propeller then supplies ``T = (tau_u - X_fins) / (1 - t_prop)``, the fins' drag at
      the actual speed included: ``n`` is the larger root of ``a n^2 + b n = T`` (``a = rho D^4
      KT_0``, ``b = rho D^3 (KT_max - KT_0) V_a / J_max <= 0``) where it is real, which is every
      ``T >= -b^2 / (4 a)`` and covers all forward thrust; below that (a braking demand the
      forward-turning propeller cannot give) the reversing branch ``n = -sqrt(-T / a)``.

    Returns ``(n [rpm], delta_s [rad], delta_r [rad])``.
    """
    u, v, w = nu_r[0], nu_r[1], nu_r[2]
    floor = params["U_alloc_min"] ** 2
    half_rho = 0.5 * params["rho"]
    k_r_floor = half_rho * ca.fmax(u ** 2 + v ** 2, floor) * params["A_rudder"] * params["CL_rudder"]
    k_s_floor = half_rho * ca.fmax(u ** 2 + w ** 2, floor) * params["A_stern"] * params["CL_stern"]
    delta_r = tau_r / (-params["x_rudder"] * k_r_floor)
    delta_s = tau_q / (params["x_stern"] * k_s_floor)
    return propeller_speed(tau_u, delta_s, delta_r, nu_r, params), delta_s, delta_r


def propeller_speed(tau_u, delta_s, delta_r, nu_r, params):
    """The shaft speed [rpm] whose thrust, with the drag of the fins at ``delta_s, delta_r``, gives the
    surge force ``tau_u`` at the relative velocity ``nu_r`` (the propeller part of :func:`allocation`,
    docs/remus100.md §5.2)."""
    k_r, k_s = fin_lift_gains(nu_r, params)
    fin_drag = -k_r * delta_r ** 2 - k_s * delta_s ** 2
    thrust = (tau_u - fin_drag) / (1 - params["t_prop"])
    D, rho = params["D_prop"], params["rho"]
    a = rho * D ** 4 * params["KT_0"]
    b = rho * D ** 3 * (params["KT_max"] - params["KT_0"]) / params["J_max"] * params["wake_factor"] * speed(nu_r)
    disc = b ** 2 + 4 * a * thrust
    forward = (-b + ca.sqrt(ca.fmax(disc, 0))) / (2 * a)
    reverse = -ca.sqrt(ca.fmax(-thrust, 0) / a)
    n_s = ca.if_else(disc >= 0, forward, reverse)
    return 60 * n_s


# --- the paper's 5-DOF parameters --------------------------------------------------------------

#: The names :func:`paper_model_parameters` returns (those of ``derivation.layout.VEHICLE_PARAMS``).
PAPER_MODEL_PARAMS = ("m11", "m22", "m33", "m55", "m66", "X_u", "X_uu", "Y_v", "Y_vv", "Z_w", "Z_ww",
                      "M_q", "M_qq", "N_r", "N_rr", "W_GM", "m")

def crossflow_moments(L, strips=CROSSFLOW_STRIPS):
    """``(sum dx, sum |x|^3 dx)`` over the cross-flow nodes: the sway/heave and pitch/yaw weights."""
    dx = L / strips
    xs = [-L / 2 + i * dx for i in range(strips + 1)]
    return sum(dx for _ in xs), sum(abs(x) ** 3 * dx for x in xs)


def paper_model_parameters(params_numeric, speed):
    """The 5-DOF diagonal model of the paper (docs/model.md §3) fitted to the REMUS 100 at ``speed``.

    Parameters
    ----------
    params_numeric : mapping
        Name -> float for every name of :data:`REMUS100_PARAMS`.
    speed : float
        Operating forward speed through the water U0 (m/s, > 0).

    Returns
    -------
    dict
        :data:`PAPER_MODEL_PARAMS`, the names of ``derivation.layout.VEHICLE_PARAMS``
        (docs/remus100.md §6):

        * ``m11, m22, m33, m55, m66``: the diagonal of M = M_RB + M_A at the CO (rigid body plus
          added mass; ``m55`` includes ``m z_g^2``); the off-diagonal ``m z_g`` couplings are dropped.
        * damping ``d_ii(x) = lin + quad |x|``: the quadratic coefficients are the model's exact
          quadratic terms (hull drag ``1/2 rho S_hull CD_0`` in surge, the cross-flow integral in
          sway, heave, pitch and yaw); the linear ones are the model's linear terms at U0: the
          decayed surge damping ``D11 exp(-D11_decay U0)``, ``D22``, ``D55``, ``D66``, and in heave
          ``D33`` plus the hull lift and drag linearised in w at U0,
          ``1/2 rho S_hull U0 (CL_alpha + CD_0)``. ``d11(U0) U0`` is the model's resistance at U0.
        * ``W_GM = z_g m g - z_b B``: the pitch restoring moment per sin(theta).
        * ``m``: the rigid-body mass (the inertia that a current's acceleration acts on).
    """
    p = {k: float(v) for k, v in params_numeric.items()}
    U0 = float(speed)
    M = numeric_mass_matrix(p)
    rho, S = p["rho"], p["S_hull"]
    weight_sum, cubic_sum = crossflow_moments(p["L_hull"])
    k_cf = 0.5 * rho * p["D_hull"] * p["Cd_crossflow"]
    return {
        "m11": M[0][0], "m22": M[1][1], "m33": M[2][2], "m55": M[4][4], "m66": M[5][5],
        "X_u": p["D11"] * math.exp(-p["D11_decay"] * U0),
        "X_uu": 0.5 * rho * S * p["CD_0"],
        "Y_v": p["D22"],
        "Y_vv": k_cf * weight_sum,
        "Z_w": p["D33"] + 0.5 * rho * S * U0 * (p["CL_alpha"] + p["CD_0"]),
        "Z_ww": k_cf * weight_sum,
        "M_q": p["D55"],
        "M_qq": k_cf * cubic_sum,
        "N_r": p["D66"],
        "N_rr": k_cf * cubic_sum,
        "W_GM": p["z_g"] * p["m"] * p["g"] - p["z_b"] * p["buoyancy"],
        "m": p["m"],
    }


def numeric_mass_matrix(params_numeric):
    """The numeric 6x6 mass matrix (nested lists) for a mapping name -> float."""
    M = mass_matrix({k: ca.DM(float(params_numeric[k])) for k in REMUS100_PARAMS})
    return ca.DM(ca.evalf(M)).full().tolist()

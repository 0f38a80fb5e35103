"""CasADi builder of the baseline controllers: LOS guidance with PID or sliding-mode autopilots
(docs/baselines.md).

What underwater vehicles fly, as controller families of the one pipeline
(``LawOptions.family``), so that the paper's law can be compared with them:

* **guidance** (docs/baselines.md §1): the position error in the path frame of
  the reference, ``(e_along, e_cross, e_vertical) = R(theta_p, psi_p)^T (p - p_d)``
  with the path angles ``psi_p = atan2(y_d', x_d')``, ``theta_p = -atan(z_d' / v_t)``;
  lookahead-based LOS (Fossen 2021, *Handbook of Marine Craft Hydrodynamics and
  Motion Control*, 2nd ed., §12.4), integral LOS (Børhaug, Pavlov and Pettersen
  2008, CDC) or adaptive LOS (Fossen 2023, IEEE TCST 31(6); its 3-D form, Fossen and
  Aguiar 2024, Automatica) giving heading and pitch commands;
* **the along-track speed law** (§1.4): the surge command is the reference
  velocity's body-x component less a saturated along-track feedback, so that
  every family tracks p_d(t) and E means the same for all;
* **autopilots** (§2): a PI surge and PID pitch and heading autopilots with
  the model's Coriolis, damping and restoring terms compensated (the model the
  paper's law has), or integral sliding-mode pitch and heading autopilots
  behind third-order reference models (Fossen 2021, §12.1.3 and §16.3; as the
  REMUS 100 of PythonVehicleSimulator); the integrators stop where the command
  is beyond its limit and integrating would push it further (anti-windup).

The law is explicit: the commanded tau never depends on tau (G = 0).
"""

from __future__ import annotations

import math

import casadi as ca

from . import model
from .controller import TimeDerivative, reference_quantities
from .layout import BASELINE_STATES, JET

#: The families of this builder: (guidance, autopilot).
FAMILIES = {"los_pid": ("los", "pid"), "ilos_pid": ("ilos", "pid"), "alos_smc": ("alos", "smc"),
            "pvs_autopilots": ("los", "pvs")}
#: Recorded quantities of the paper's law that a baseline does not have (recorded as NaN).
UNDEFINED = ("alpha_d", "beta_d", "e_alpha", "e_beta", "alpha_d_dot", "beta_d_dot", "V5")


def ssa(angle):
    """The smallest signed angle, wrapped to [-pi, pi) (Fossen 2021, §12.1; ``ssa`` of MSS).

    ``a - 2 pi floor((a + pi) / (2 pi))``: ``a`` itself, exactly, for |a| < pi (but within a rounding
    of +-pi), where MSS's ``atan2(sin a, cos a)`` rounds; one floor where that takes three library calls
    (docs/baselines.md §8). The SymPy twin keeps atan2(sin, cos): the same angle."""
    two_pi = 2 * math.pi
    return angle - two_pi * ca.floor((angle + math.pi) / two_pi)


def path_frame_errors(position, jet):
    """``(e_along, e_cross, e_vertical)``: ``p - p_d`` in the path frame ``R(theta_p, psi_p)`` (docs/baselines.md §1.1)."""
    _, _, psi_p, theta_p = reference_quantities(jet)
    return ca.mtimes(model.rotation(theta_p, psi_p).T, position - jet[JET.slice("p_d0")])


def guidance(errors, states, gains, kind):
    """Heading and pitch commands and the guidance states' rates (docs/baselines.md §1.2-1.3).

    ``errors``: ``(e_along, e_cross, e_vertical)``; ``states``: dict of the baseline states.
    Returns ``(chi, gamma, rates)``: the offsets of the commands from the path angles
    (``psi_cmd = psi_p + chi``, ``theta_cmd = theta_p + gamma``) and a dict of the rates of
    ``ilos_y, ilos_z, crab_h, crab_v`` (zero where ``kind`` does not use them).
    """
    e_c, e_v = errors[1], errors[2]
    d_h, d_v = gains["los_delta_h"], gains["los_delta_v"]
    zero = ca.SX(0)
    rates = dict(ilos_y=zero, ilos_z=zero, crab_h=zero, crab_v=zero)
    if kind == "los":
        return -ca.atan(e_c / d_h), ca.atan(e_v / d_v), rates
    if kind == "ilos":  # Børhaug, Pavlov and Pettersen (2008), eq. (11)-(12), in each plane
        y_eff = e_c + gains["ilos_kappa_h"] * states["ilos_y"]
        z_eff = e_v + gains["ilos_kappa_v"] * states["ilos_z"]
        rates.update(ilos_y=d_h * e_c / (d_h**2 + y_eff**2), ilos_z=d_v * e_v / (d_v**2 + z_eff**2))
        return -ca.atan(y_eff / d_h), ca.atan(z_eff / d_v), rates
    # ALOS (Fossen 2023, eq. (20)-(21); Fossen and Aguiar 2024 for the vertical plane)
    rates.update(crab_h=gains["alos_gamma_h"] * d_h * e_c / ca.sqrt(d_h**2 + e_c**2),
                 crab_v=gains["alos_gamma_v"] * d_v * e_v / ca.sqrt(d_v**2 + e_v**2))
    return -states["crab_h"] - ca.atan(e_c / d_h), states["crab_v"] + ca.atan(e_v / d_v), rates


def reference_model(command, angle, rate, acc, omega, zeta):
    """Third-order reference model x''' = w^3 ssa(cmd - x) - (2 zeta + 1) w x'' - (2 zeta + 1) w^2 x'
    (Fossen 2021, eq. (12.10); refModel3 of PythonVehicleSimulator; the error wrapped so that a heading command that jumps
    by 2 pi does not spin the reference)."""
    jerk = omega**3 * ssa(command - angle) - (2 * zeta + 1) * omega * acc - (2 * zeta + 1) * omega**2 * rate
    return ca.vertcat(rate, acc, jerk)


def _sat(x):
    """``min(max(x, -1), 1)``: the boundary layer of PVS's ``integralSMC``."""
    return ca.fmin(ca.fmax(x, -1), 1)


def pvs_autopilots(s, g, z_cmd, psi_cmd):
    """PythonVehicleSimulator's REMUS 100 depth and heading autopilots on the fins (docs/baselines.md §2.5).

    Returns ``(delta_s, delta_r, theta_d, rates, outputs)``: the stern-plane and rudder commands, the
    depth loop's pitch command, the rates of the states it moves (``depth_cmd_filtered``,
    ``int_depth``, ``int_theta``, ``int_psi`` and the heading reference model) and ``e_r``, ``r_t``,
    ``r_t_dot``.
    """
    z, theta = s["z"], s["theta"]
    # depth -> pitch -> stern planes (PVS remus100.py l.460-470)
    z_f = s["depth_cmd_filtered"]
    theta_d = g["pvs_kp_z"] * ((z - z_f) + s["int_depth"] / g["pvs_t_z"])
    e_theta = ssa(theta - theta_d)
    delta_s = (g["pvs_kp_theta"] * e_theta + g["pvs_kd_theta"] * s["q"] + g["pvs_ki_theta"] * s["int_theta"]
               + g["pvs_k_w"] * s["w"])
    # heading: integral SMC on the Nomoto model (PVS control.py integralSMC), rate-limited reference model
    rate, acc = s["psi_ref_rate"], s["psi_ref_acc"]
    reference = reference_model(psi_cmd, s["psi_ref"], rate, acc, g["pvs_ref_omega"], g["pvs_ref_zeta"])
    limited = ca.logic_and(ca.fabs(rate) >= g["pvs_r_max"], acc * rate > 0)
    lam = g["pvs_lambda"]
    e_psi = ssa(s["psi"] - s["psi_ref"])
    e_r = s["r"] - rate
    sigma = e_r + 2 * lam * e_psi + lam**2 * s["int_psi"]
    r_r = rate - 2 * lam * e_psi - lam**2 * s["int_psi"]
    r_r_dot = acc - 2 * lam * e_r - lam**2 * e_psi
    delta_r = (g["pvs_nomoto_t"] * r_r_dot + r_r - g["pvs_kd"] * sigma
               - g["pvs_k_sigma"] * _sat(sigma / g["pvs_phi"])) / g["pvs_nomoto_k"]
    rates = dict(depth_cmd_filtered=g["pvs_omega_z"] * (z_cmd - z_f), int_depth=z - z_f, int_theta=e_theta,
                 int_psi=e_psi, psi_ref=reference[0], psi_ref_rate=ca.if_else(limited, 0, reference[1]),
                 psi_ref_acc=reference[2])
    return delta_s, delta_r, theta_d, rates, dict(e_r=e_r, r_t=rate, r_t_dot=acc)


def _anti_windup(error, tau, tau_max, saturated=None):
    """The integrator's rate: ``error``, or 0 where ``|tau| > tau_max`` (or the actuator that delivers
    ``tau`` is ``saturated``, on the REMUS 100's fins) and integrating would push ``tau`` further (the
    integral enters ``tau`` with a minus sign) (docs/baselines.md §2.4)."""
    beyond = ca.fabs(tau) > tau_max
    if saturated is not None:
        beyond = ca.logic_or(beyond, saturated)
    return ca.if_else(ca.logic_and(beyond, tau * error < 0), 0, error)


def integrator_rates(q, tau_max, saturated):
    """The rates of int_u, int_theta, int_psi with the anti-windup that also sees the actuators'
    saturation (``saturated``: the flags of the propeller, stern planes and rudder, the actuators of
    tau_u, tau_q, tau_r; docs/baselines.md §2.4)."""
    errors, tau = q["integrator_errors"], q["tau"]
    return ca.vertcat(*(_anti_windup(errors[j], tau[j], tau_max[j], saturated[j]) for j in range(3)))


def build_baseline(state, jet, vehicle, gains, tau_max, options):
    """Build a baseline controller (``options.family``) and the quantities the closed loop records.

    Parameters
    ----------
    state : dict of SX
        The state as the controller sees it, by name (the 5-DOF plant part and
        ``layout.BASELINE_STATES``).
    jet : SX (12,)
        p_d, p_d', p_d'', p_d'''.
    vehicle : dict of SX
        The controller's model (``layout.VEHICLE_PARAMS``): the inertia that scales
        the acceleration gains, and the terms the autopilots compensate.
    gains : dict of SX
        ``layout.BASELINE_PARAMS``.
    tau_max : SX (3,)
        The input limits, for the anti-windup.
    options : LawOptions

    Returns
    -------
    dict of SX
        The keys of :func:`derivation.controller.build_controller` (docs/baselines.md §4 says what
        each means for a baseline; :data:`UNDEFINED` are NaN), ``baseline_dot`` (the rates of
        ``layout.BASELINE_STATES``), ``track_errors`` and ``attitude_commands``; for
        ``pvs_autopilots`` also ``fin_commands`` (tau_u, delta_s, delta_r), whose ``tau`` the REMUS
        loop computes from the actuators (docs/baselines.md §2.5).

    Notes
    -----
    This function is long because it wires guidance, speed law and the three autopilots in the
    order of the signal, and each block's names are read by the next.
    """
    s, g = state, gains
    kind, autopilot = FAMILIES[options.family]
    theta, psi = s["theta"], s["psi"]
    nu = ca.vertcat(s["u"], s["v"], s["w"], s["q"], s["r"])
    position = ca.vertcat(s["x"], s["y"], s["z"])
    plant_state = ca.vertcat(position, theta, psi, nu)

    # Guidance (§1): path-frame errors, LOS commands, the speed law.
    v_t, v_p, psi_p, theta_p = reference_quantities(jet)
    track = path_frame_errors(position, jet)
    chi, gamma, guidance_rates = guidance(track, s, g, kind)
    psi_cmd, theta_cmd = psi_p + chi, theta_p + gamma
    R = model.rotation(theta, psi)
    u_ff = ca.mtimes(R.T, jet[JET.slice("p_d1")])[0]
    e_s = track[0]
    u_los = u_ff - g["speed_k"] * e_s / ca.sqrt(1 + (e_s / g["speed_delta"]) ** 2)

    # Rates along the controller's model (no disturbance estimate: a baseline has none); the
    # guidance states move with their own rates.  Nothing differentiated here depends on nu'.
    tau_sym = ca.SX.sym("tau", 3)
    x_dot_model = ca.vertcat(model.kinematics(theta, psi, nu), model.dynamics(vehicle, theta, nu, tau_sym,
                                                                              ca.DM.zeros(5)))
    along_model = TimeDerivative(plant_state, x_dot_model, jet)
    guide = ca.vertcat(*(s[n] for n in ("ilos_y", "ilos_z", "crab_h", "crab_v")))
    guide_dot = ca.vertcat(*(guidance_rates[n] for n in ("ilos_y", "ilos_z", "crab_h", "crab_v")))

    def rate(expr):
        value = along_model(expr) + ca.jtimes(expr, guide, guide_dot)
        if ca.depends_on(value, tau_sym):
            raise RuntimeError("a baseline's command rate depends on tau")
        return value

    u_los_dot = rate(u_los)
    f_u, _, _, f_q, f_r = model.coriolis_restoring(vehicle, theta, nu)
    m11, m55, m66 = vehicle["m11"], vehicle["m55"], vehicle["m66"]

    # Surge (§2.1): PI with the model compensated and the speed command's rate fed forward.
    e_u = s["u"] - u_los
    regulated_u = g["pid_kp_u"] * e_u + g["pid_ki_u"] * s["int_u"]
    tau_u = m11 * (u_los_dot - f_u - regulated_u)

    zero, nan = ca.SX(0), ca.SX(float("nan"))
    baseline_dot = {n: zero for n in BASELINE_STATES}
    baseline_dot.update(guidance_rates, int_u=_anti_windup(e_u, tau_u, tau_max[0]))
    fin_commands = None
    if autopilot == "pvs":  # §2.5: PVS's autopilots command the fins; the loop makes them forces
        delta_s, delta_r, theta_cmd, pvs_rates, pvs = pvs_autopilots(s, g, jet[JET.index("z_d")], psi_cmd)
        baseline_dot.update(pvs_rates)
        fin_commands = ca.vertcat(tau_u, delta_s, delta_r)
        tau = ca.vertcat(tau_u, nan, nan)  # replaced by the commanded actuators' forces in the REMUS loop
        e_q, e_r, q_target, r_target, q_acc, r_acc = s["q"], pvs["e_r"], zero, pvs["r_t"], zero, pvs["r_t_dot"]
        regulated_q, regulated_r = delta_s, delta_r
    else:
        if autopilot == "pid":  # §2.2: PID on the guidance commands, their rates fed to the D terms
            q_target, r_target = rate(theta_cmd), ca.cos(theta) * rate(psi_cmd)
            e_theta_ap, e_psi_ap = theta - theta_cmd, ssa(psi - psi_cmd)
            e_q, e_r = s["q"] - q_target, s["r"] - r_target
            regulated_q = (g["pid_kp_theta"] * e_theta_ap + g["pid_kd_theta"] * e_q
                           + g["pid_ki_theta"] * s["int_theta"])
            regulated_r = g["pid_kp_psi"] * e_psi_ap + g["pid_kd_psi"] * e_r + g["pid_ki_psi"] * s["int_psi"]
            q_acc = r_acc = zero  # no acceleration feedforward
        else:  # §2.3: integral sliding mode behind the reference models
            psi_ref = reference_model(psi_cmd, s["psi_ref"], s["psi_ref_rate"], s["psi_ref_acc"], g["ref_omega_psi"],
                                      g["ref_zeta_psi"])
            theta_ref = reference_model(theta_cmd, s["theta_ref"], s["theta_ref_rate"], s["theta_ref_acc"],
                                        g["ref_omega_theta"], g["ref_zeta_theta"])
            baseline_dot.update(zip(BASELINE_STATES[7:13], [psi_ref[i] for i in range(3)]
                                    + [theta_ref[i] for i in range(3)]))
            q_target, r_target = s["theta_ref_rate"], s["psi_ref_rate"]
            q_acc, r_acc = s["theta_ref_acc"], s["psi_ref_acc"]
            e_theta_ap, e_psi_ap = theta - s["theta_ref"], ssa(psi - s["psi_ref"])
            e_q, e_r = s["q"] - q_target, s["r"] - r_target
            lam_q, lam_r = g["smc_lambda_theta"], g["smc_lambda_psi"]
            s_q = e_q + 2 * lam_q * e_theta_ap + lam_q**2 * s["int_theta"]
            s_r = e_r + 2 * lam_r * e_psi_ap + lam_r**2 * s["int_psi"]
            # Fossen (2021) eq. (16.479): the surface's rate cancelled, then -K_d s - K_s sat(s / phi) (tanh here)
            regulated_q = (2 * lam_q * e_q + lam_q**2 * e_theta_ap + g["smc_kd_theta"] * s_q
                           + g["smc_k_theta"] * ca.tanh(s_q / g["smc_phi_theta"]))
            regulated_r = (2 * lam_r * e_r + lam_r**2 * e_psi_ap + g["smc_kd_psi"] * s_r
                           + g["smc_k_psi"] * ca.tanh(s_r / g["smc_phi_psi"]))
        tau_q = m55 * (q_acc - f_q - regulated_q)
        tau_r = m66 * (r_acc - f_r - regulated_r)
        tau = ca.vertcat(tau_u, tau_q, tau_r)
        baseline_dot.update(int_theta=_anti_windup(e_theta_ap, tau_q, tau_max[1]),
                            int_psi=_anti_windup(e_psi_ap, tau_r, tau_max[2]))

    e_body = ca.mtimes(R.T, position - jet[JET.slice("p_d0")])
    return dict(
        e_x=e_body[0], e_y=e_body[1], e_z=e_body[2], e_theta=theta - theta_p, e_psi=psi - psi_p,
        e=ca.sqrt(1 + ca.sumsqr(e_body)),
        **{name: nan for name in UNDEFINED},
        e_u=e_u, e_q=e_q, e_r=e_r,
        u_d=u_los, q_d=q_target, r_d=r_target, u_d_dot=u_los_dot,
        q_d_dot=q_acc, r_d_dot=r_acc, q_d_dot_used=q_acc, r_d_dot_used=r_acc,
        theta_d=theta_p, psi_d=psi_p, v_t=v_t, v_p=v_p,
        G=ca.SX.zeros(3, 3), decoupling_det=ca.SX(1), tau=tau,
        regulated=ca.vertcat(regulated_u, regulated_q, regulated_r),
        S_dot=ca.SX.zeros(3), what_dot=ca.SX.zeros(3), filter_dot=ca.SX.zeros(4),
        baseline_dot=ca.vertcat(*(baseline_dot[n] for n in BASELINE_STATES)),
        track_errors=track, attitude_commands=ca.vertcat(theta_cmd, psi_cmd),
        **({"integrator_errors": ca.vertcat(e_u, e_theta_ap, e_psi_ap)} if fin_commands is None
           else {"fin_commands": fin_commands}),
    )

"""CasADi builder of the tracking controller (paper Sections 3-4; docs/law.md).

One builder, :func:`build_controller`, with the variants as options
(:class:`LawOptions`): the paper's virtual rates (Eq. 23) or Xu et al.'s
(Appendix Eq. 47); the corrected cross terms (docs/law.md §3) or Eq. (29) as printed;
the shunting regulator (Eq. 28) or linear regulation (docs/law.md §6).

Time derivatives of the virtual controls are total derivatives computed by
automatic differentiation along the controller's model (docs/law.md §5), never by
finite differences.  Because q_d' and r_d' depend on nu', they are affine in
tau, and the law tau = F + G tau is solved exactly (docs/law.md §5).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from . import model
from .layout import JET, JET_LEVELS

#: The allowed values of every structural option, declared once: the generator
#: writes them into ``generated/manifest.json`` and the runtime (scenario
#: validation) reads them from there.  The first value is the default.
LAW_OPTION_VALUES = {
    "family": ("paper", "los_pid", "ilos_pid", "alos_smc", "pvs_autopilots"),
    "virtual_rates": ("eq23", "eq47"),
    "cross_terms": ("corrected", "printed"),
    "regulator": ("bio", "linear"),
    "derivatives": ("exact", "filtered"),
    "rate_error": ("virtual", "filter_output"),
    "position_coupling": ("raw", "normalized"),
    "velocity_feedforward": ("sway_heave", "none"),
    "virtual_velocity_limit": ("none", "smooth"),
    "environment": ("still", "ocean"),
    "plant": ("paper", "remus100"),
    "inputs": ("forces", "fins"),
}

#: The options of the paper's law alone (a baseline family keeps their defaults).
PAPER_LAW_OPTIONS = ("virtual_rates", "cross_terms", "regulator", "derivatives", "rate_error", "position_coupling",
                     "velocity_feedforward", "virtual_velocity_limit")


@dataclass(frozen=True)
class LawOptions:
    """Options of the controller builder (docs/law.md §9).

    Parameters
    ----------
    family : {"paper", "los_pid", "ilos_pid", "alos_smc", "pvs_autopilots"}
        The controller: the paper's backstepping law (every option below), or a
        baseline of ``derivation.baseline`` (docs/baselines.md): LOS, integral
        LOS or adaptive LOS guidance with the along-track speed law, and PID or
        integral sliding-mode autopilots; "pvs_autopilots", PythonVehicleSimulator's
        REMUS 100 autopilots on the fins (REMUS 100 with ``inputs="fins"`` only). The paper's law's own options
        (``virtual_rates`` .. ``virtual_velocity_limit``) keep their defaults in a
        baseline; ``environment``, ``plant`` and ``inputs`` apply to every family.
    virtual_rates : {"eq23", "eq47"}
        "eq23": r_d, q_d of Eq. (23); "eq47": Xu et al.'s Appendix Eq. (47),
        with cos(e_psi), cos(e_theta) in the denominators (singular at +-90 deg).
    cross_terms : {"corrected", "printed"}
        "corrected": the pairing Eq. (27) needs (docs/law.md §3); "printed":
        Eq. (29) and (52) as printed, with the cross terms of tau_q and tau_r
        swapped.
    regulator : {"bio", "linear"}
        "bio": the shunting model outputs S_i (Eq. 28); "linear": S_i replaced
        by (B_j / A_j) e_i (docs/law.md §6).
    derivatives : {"exact", "filtered"}
        "exact": q_d', r_d' by AD along the controller's model, the implicit
        law solved exactly (docs/law.md §5).  "filtered": q_d', r_d' replaced
        by the derivative of the command filters x'' = w^2 (q_d - x) - 2 zeta w x'
        (a departure from the paper: the law no longer contains tau, G = 0).
    rate_error : {"virtual", "filter_output"}
        e_q = q - q_d (keeps the cross-term cancellation of Eq. 27), or
        q - x_f (command-filtered backstepping without compensation).
    position_coupling : {"raw", "normalized"}
        Cross terms e_x, e_y, e_z of Eq. (19) (from V1 = |p_e|^2 / 2), or
        e_x/e, e_y/e, e_z/e (from V1 = sqrt(1 + |p_e|^2) - 1): bounded by 1.
    velocity_feedforward : {"sway_heave", "none"}
        The -v and +w of alpha_d, beta_d in Eq. (17), or none (sway and heave
        treated as bounded perturbations).
    virtual_velocity_limit : {"none", "smooth"}
        "smooth": alpha_d, beta_d limited to |sin e_psi|, |sin e_theta| <=
        the run-time ``virtual_velocity_max`` (exactly the identity when it
        is inf).  A structural option because its AD terms cost about 20 %
        of the exact law's step even when the bound is inf.
    environment : {"still", "ocean"}
        An option of the closed loop, not of the law: "still" is the paper's
        loop (still water, the true state, ideal actuators); "ocean" adds the
        current (the plant on the relative velocity), the measured state the
        controller sees and the first-order actuators (docs/environment.md).
        Structural because the ocean terms cost 15-30 % of a step even when
        they are all zero.
    plant : {"paper", "remus100"}
        An option of the closed loop: the vehicle the law drives. "paper": the
        5-DOF vehicle of Eq. (3)-(4); "remus100": the REMUS 100 six-DOF plant
        (docs/remus100.md), of which the law reads the 5-DOF part
        (x, y, z, theta, psi, u, v, w, q, r; roll is not controlled), with the
        derived 5-DOF parameters as its model. Each plant is a variant family
        with its own layouts (``derivation.layout.FAMILY_LAYOUTS``). The
        REMUS plant always takes the current (zero current: exactly the
        still-water plant) and reads its sensors through the hold's flag where
        they are on, so it has ``environment="still"`` only (no first-order
        force actuators).
    inputs : {"forces", "fins"}
        How the law's (tau_u, tau_q, tau_r) reach the REMUS 100: "forces" as
        ideal generalised forces X, M, N; "fins": allocated to shaft speed,
        stern planes and rudder at the current speed, through the actuators'
        magnitude limits, rate limits and lags (docs/remus100.md §5). The
        paper's vehicle has "forces" only.
    """

    family: str = LAW_OPTION_VALUES["family"][0]
    virtual_rates: str = LAW_OPTION_VALUES["virtual_rates"][0]
    cross_terms: str = LAW_OPTION_VALUES["cross_terms"][0]
    regulator: str = LAW_OPTION_VALUES["regulator"][0]
    derivatives: str = LAW_OPTION_VALUES["derivatives"][0]
    rate_error: str = LAW_OPTION_VALUES["rate_error"][0]
    position_coupling: str = LAW_OPTION_VALUES["position_coupling"][0]
    velocity_feedforward: str = LAW_OPTION_VALUES["velocity_feedforward"][0]
    virtual_velocity_limit: str = LAW_OPTION_VALUES["virtual_velocity_limit"][0]
    environment: str = LAW_OPTION_VALUES["environment"][0]
    plant: str = LAW_OPTION_VALUES["plant"][0]
    inputs: str = LAW_OPTION_VALUES["inputs"][0]

    def __post_init__(self):
        for name, allowed in LAW_OPTION_VALUES.items():
            if getattr(self, name) not in allowed:
                raise ValueError(f"LawOptions.{name}={getattr(self, name)!r}; allowed: {allowed}")
        if self.family != "paper":
            changed = [n for n in PAPER_LAW_OPTIONS if getattr(self, n) != LAW_OPTION_VALUES[n][0]]
            if changed:
                raise ValueError(f"LawOptions {', '.join(changed)} are options of the paper's law, not of "
                                 f"family={self.family!r}")
        if self.family == "pvs_autopilots" and (self.plant, self.inputs) != ("remus100", "fins"):
            raise ValueError("LawOptions.family='pvs_autopilots' commands the REMUS 100's fins: it needs "
                             "plant='remus100', inputs='fins'")
        if self.plant == "paper" and self.inputs != "forces":
            raise ValueError(f"LawOptions.inputs={self.inputs!r} needs plant='remus100' (the paper's vehicle has "
                             "generalised forces only)")
        if self.plant == "remus100" and self.environment != "still":
            raise ValueError("LawOptions.environment='ocean' is the paper's vehicle's loop; the remus100 plant takes "
                             "the current always (environment='still')")


class TimeDerivative:
    """Total time derivative along the controller's model and the reference jet.

    d/dt f(x, p_d, .., p_d''') = df/dx x' + sum_k df/dp_d^(k) p_d^(k+1), with
    x' the controller's model of Eq. (3)-(4) (docs/law.md §5).  The jet is known up to
    p_d''', so an expression that already depends on p_d''' cannot be
    differentiated: that raises instead of silently dropping p_d''''.
    """

    def __init__(self, plant_state, plant_state_dot, jet):
        self.x = plant_state
        self.x_dot = plant_state_dot
        self.jet = jet  # 12 symbols: p_d, p_d', p_d'', p_d'''

    def __call__(self, expr):
        if ca.depends_on(expr, self.jet[JET.slice("p_d3")]):
            raise ValueError("expression depends on p_d''': its derivative needs p_d''''")
        return (ca.jtimes(expr, self.x, self.x_dot)
                + ca.jtimes(expr, self.jet[JET.slice("differentiable")], self.jet[JET.slice("rates")]))


def reference_quantities(jet):
    """Desired speeds and attitude from the jet (Eq. 5 with atan2, Eq. 8; docs/reference.md §3)."""
    xd1, yd1, zd1 = (jet[JET.index(n)] for n in JET_LEVELS[1])
    v_t = ca.sqrt(xd1**2 + yd1**2)
    v_p = ca.sqrt(xd1**2 + yd1**2 + zd1**2)
    psi_d = ca.atan2(yd1, xd1)
    theta_d = -ca.atan(zd1 / v_t)
    return v_t, v_p, psi_d, theta_d


def build_controller(state, jet, vehicle, gains, options=LawOptions()):
    """Build the control law and every intermediate quantity.

    Parameters
    ----------
    state : dict of SX
        Closed-loop state symbols by name (``derivation.layout.STATE_NAMES``).
    jet : SX (12,)
        p_d, p_d', p_d'', p_d'''.
    vehicle : dict of SX
        The controller's model of the vehicle (``layout.VEHICLE_PARAMS``).
    gains : dict of SX
        ``layout.CONTROLLER_PARAMS``.
    options : LawOptions

    Returns
    -------
    dict of SX
        Errors (Eq. 6-7, 16, 18, 24), virtual controls (Eq. 17, 23 or 47) and
        their exact derivatives at the solved tau (``q_d_dot_used``,
        ``r_d_dot_used``: what the law uses), the decoupling matrix G and
        ``decoupling_det`` = det(I - G) (1 where derivatives are filtered),
        the commanded ``tau`` (3,), and the right-hand sides ``S_dot``,
        ``what_dot``, ``filter_dot``.

    Notes
    -----
    This function is long because it transcribes the law equation by equation in the paper's order,
    Eq. (6) to (30): each block is one group of equations, whose names the next blocks read, and
    the order of the SX operations is the generated code's (split apart, the blocks would only pass
    twenty intermediate quantities between them).
    """
    s = state
    theta, psi = s["theta"], s["psi"]
    nu = ca.vertcat(s["u"], s["v"], s["w"], s["q"], s["r"])
    plant_state = ca.vertcat(s["x"], s["y"], s["z"], theta, psi, nu)
    what = ca.vertcat(s["what_u"], s["what_q"], s["what_r"])
    S = ca.vertcat(s["S_u"], s["S_q"], s["S_r"])
    g = gains

    # Controller's model (docs/law.md §5): estimates on (u, q, r), nothing on (v, w);
    # tau is a free symbol here, the unknown of the implicit law.
    tau = ca.SX.sym("tau", 3)
    model_force = ca.vertcat(what[0], 0, 0, what[1], what[2])
    x_dot_model = ca.vertcat(
        model.kinematics(theta, psi, nu), model.dynamics(vehicle, theta, nu, tau, model_force)
    )
    D = TimeDerivative(plant_state, x_dot_model, jet)

    v_t, v_p, psi_d, theta_d = reference_quantities(jet)
    R = model.rotation(theta, psi)
    e_body = ca.mtimes(R.T, ca.vertcat(s["x"], s["y"], s["z"]) - jet[JET.slice("p_d0")])  # Eq. (6)
    e_x, e_y, e_z = e_body[0], e_body[1], e_body[2]
    e_theta = theta - theta_d
    e_psi = psi - psi_d  # used only through sin and cos (docs/law.md §1)
    e = ca.sqrt(1 + ca.sumsqr(e_body))
    # Position cross terms of Eq. (19): e_i, or e_i / e (options.position_coupling).
    coupling = 1 if options.position_coupling == "raw" else 1 / e
    c_x, c_y, c_z = coupling * e_x, coupling * e_y, coupling * e_z

    # Virtual velocities (Eq. 16-18), optionally without the v, w feed-forward
    # and smoothly limited to |sin e_psi|, |sin e_theta| <= virtual_velocity_max.
    alpha = v_t * ca.sin(e_psi)
    beta = v_p * ca.sin(e_theta)
    u_d = -g["k1"] * e_x / e + v_p * ca.sin(theta_d) * ca.sin(theta) + v_t * ca.cos(theta) * ca.cos(e_psi)
    feedforward = 1 if options.velocity_feedforward == "sway_heave" else 0
    alpha_d = -g["k2"] * e_y / e - feedforward * s["v"]
    beta_d = g["k3"] * e_z / e - v_t * ca.sin(theta) * (ca.cos(e_psi) - 1) + feedforward * s["w"]
    if options.virtual_velocity_limit == "smooth":
        inv_max = 1 / g["virtual_velocity_max"]  # 0 when inf: then exactly the identity, and finite AD
        alpha_d = alpha_d / ca.sqrt(1 + (alpha_d * inv_max / v_t) ** 2)
        beta_d = beta_d / ca.sqrt(1 + (beta_d * inv_max / v_p) ** 2)
    e_u = s["u"] - u_d
    e_alpha = alpha - alpha_d
    e_beta = beta - beta_d

    # Virtual rates (Eq. 23, or Appendix Eq. 47 with l_i = k_i).
    alpha_d_dot, beta_d_dot = D(alpha_d), D(beta_d)
    yaw_num = (-g["k4"] * e_alpha - c_y + alpha_d_dot - D(v_t) * ca.sin(e_psi)) * ca.cos(theta)
    pitch_num = -g["k5"] * e_beta + c_z + beta_d_dot - D(v_p) * ca.sin(e_theta)
    yaw_den, pitch_den = v_t, v_p
    if options.virtual_rates == "eq47":
        yaw_den, pitch_den = v_t * ca.cos(e_psi), v_p * ca.cos(e_theta)
    r_d = yaw_num / yaw_den + D(psi_d) * ca.cos(theta)
    q_d = pitch_num / pitch_den + D(theta_d)

    # Command filters on q_d, r_d (used by the law only if derivatives="filtered").
    w_f, zeta_f = g["filter_omega"], g["filter_zeta"]
    xf_q, xf_q_dot, xf_r, xf_r_dot = s["xf_q"], s["xf_q_dot"], s["xf_r"], s["xf_r_dot"]
    filter_dot = ca.vertcat(
        xf_q_dot, w_f**2 * (q_d - xf_q) - 2 * zeta_f * w_f * xf_q_dot,
        xf_r_dot, w_f**2 * (r_d - xf_r) - 2 * zeta_f * w_f * xf_r_dot,
    )
    if options.rate_error == "virtual":
        e_q, e_r = s["q"] - q_d, s["r"] - r_d
    else:
        e_q, e_r = s["q"] - xf_q, s["r"] - xf_r
    errors = ca.vertcat(e_u, e_q, e_r)

    # Regulated velocity errors: shunting outputs S (Eq. 28) or linear K e.
    A = ca.vertcat(g["A_u"], g["A_q"], g["A_r"])
    B = ca.vertcat(g["B_u"], g["B_q"], g["B_r"])
    Dlow = ca.vertcat(g["D_u"], g["D_q"], g["D_r"])
    excite, inhibit = ca.fmax(errors, 0), ca.fmax(-errors, 0)
    S_dot = -A * S + (B - S) * excite - (Dlow + S) * inhibit
    regulated = S if options.regulator == "bio" else B / A * errors

    # Disturbance estimator (docs/law.md §4): what_i' = e_i / c_i - sigma_i what_i,
    # with projection onto |what_i| <= what_max_i (inf = off; Ioannou & Sun,
    # Robust Adaptive Control, Sec. 8.5.6 / 4.11.3).
    c = ca.vertcat(g["c_u"], g["c_q"], g["c_r"])
    sigma = ca.vertcat(g["sigma_u"], g["sigma_q"], g["sigma_r"])
    what_max = ca.vertcat(g["what_max_u"], g["what_max_q"], g["what_max_r"])
    raw_rate = errors / c - sigma * what
    outward = ca.logic_or(ca.logic_and(what >= what_max, raw_rate > 0), ca.logic_and(what <= -what_max, raw_rate < 0))
    what_dot = ca.if_else(outward, ca.DM.zeros(3), raw_rate)

    # Control law (Eq. 29-30, corrected in docs/law.md §3).
    cross_pitch = e_beta * v_p * ca.cos(e_theta)
    cross_yaw = e_alpha * v_t * ca.cos(e_psi) / ca.cos(theta)
    if options.cross_terms == "printed":
        cross_pitch, cross_yaw = cross_yaw, cross_pitch
    f_u, _, _, f_q, f_r = model.coriolis_restoring(vehicle, theta, nu)
    u_d_dot, q_d_dot, r_d_dot = D(u_d), D(q_d), D(r_d)
    if options.derivatives == "exact":
        q_d_dot_used, r_d_dot_used = q_d_dot, r_d_dot
    else:
        q_d_dot_used, r_d_dot_used = xf_q_dot, xf_r_dot
    law = ca.vertcat(
        vehicle["m11"] * (u_d_dot - f_u - c_x - regulated[0]) - what[0],
        vehicle["m55"] * (q_d_dot_used - f_q - cross_pitch - regulated[1]) - what[1],
        vehicle["m66"] * (r_d_dot_used - f_r - cross_yaw - regulated[2]) - what[2],
    )

    # Implicit law tau = F + G tau (docs/law.md §5), solved exactly.
    G = ca.jacobian(law, tau)
    if ca.depends_on(G, tau):
        raise RuntimeError("control law is not affine in tau")
    if not all(G[0, j].is_zero() for j in range(3)):
        raise RuntimeError("tau_u row of G is not structurally zero")
    for name, expr in (("u_d'", u_d_dot), ("alpha_d'", alpha_d_dot), ("beta_d'", beta_d_dot)):
        if ca.depends_on(expr, tau):
            raise RuntimeError(f"{name} depends on tau (docs/law.md §5: it cannot)")
    F = ca.substitute(law, tau, ca.DM.zeros(3))
    tau_u = F[0]
    a11, a12, a21, a22 = 1 - G[1, 1], -G[1, 2], -G[2, 1], 1 - G[2, 2]
    b1 = F[1] + G[1, 0] * tau_u
    b2 = F[2] + G[2, 0] * tau_u
    decoupling_det = a11 * a22 - a12 * a21  # det(I - G), first row of G is zero
    tau_cmd = ca.vertcat(tau_u, (b1 * a22 - a12 * b2) / decoupling_det, (a11 * b2 - a21 * b1) / decoupling_det)

    def at_solution(expr):
        return ca.substitute(expr, tau, tau_cmd)

    return dict(
        e_x=e_x, e_y=e_y, e_z=e_z, e_theta=e_theta, e_psi=e_psi, e=e,
        alpha=alpha, beta=beta,
        e_u=e_u, e_q=e_q, e_r=e_r, e_alpha=e_alpha, e_beta=e_beta,
        u_d=u_d, q_d=q_d, r_d=r_d, alpha_d=alpha_d, beta_d=beta_d,
        u_d_dot=u_d_dot, alpha_d_dot=alpha_d_dot, beta_d_dot=beta_d_dot,
        q_d_dot=at_solution(q_d_dot), r_d_dot=at_solution(r_d_dot),
        q_d_dot_used=at_solution(q_d_dot_used), r_d_dot_used=at_solution(r_d_dot_used),
        theta_d=theta_d, psi_d=psi_d, v_t=v_t, v_p=v_p,
        G=G, F=F, decoupling_det=decoupling_det, tau=tau_cmd,
        regulated=regulated, S_dot=S_dot, what_dot=what_dot, filter_dot=filter_dot,
    )

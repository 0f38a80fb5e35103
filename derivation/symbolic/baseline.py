"""The baselines: LOS, integral LOS and adaptive LOS guidance with PID or sliding-mode autopilots.

The SymPy twin of the baseline controller families (``derivation/baseline.py``), derived from
docs/baselines.md §1-§4 alone:

* the path frame and the track errors ``(e_along, e_cross, e_vertical) = R(theta_p, psi_p)^T
  (p - p_d)`` (§1.1);
* the guidance laws of the heading and pitch commands, LOS, integral LOS (states ``ilos_y``,
  ``ilos_z``) and adaptive LOS (crab-angle estimates ``crab_h``, ``crab_v``) (§1.2-1.3);
* the along-track speed law ``u_cmd`` (§1.4);
* the PI surge autopilot (§2.1), the PID pitch and heading autopilots (§2.2), and the integral
  sliding-mode autopilots behind third-order reference models (§2.3), each in accelerations times
  the inertia of the controller's model (``m11, m55, m66``, the ``f_u, f_q, f_r`` of
  :func:`.model.f_terms`), with no disturbance estimate;
* the conditional-integration anti-windup of the three integrators (§2.4);
* the recorded outputs as §4 defines them for a baseline (:data:`NAN_OUTPUTS` are NaN);
* PythonVehicleSimulator's REMUS 100 autopilots on the fins (``pvs_autopilots``, §2.5): the depth
  low-pass and PI giving a pitch command, the pitch PID on the stern planes, the integral sliding mode
  on a Nomoto model behind the rate-limited heading reference model on the rudder, and the speed law
  with the PI surge for the propeller (:func:`pvs_autopilots`). They command the fins directly:
  the generalised forces are those of :mod:`.remus100_closed_loop`, the only loop of this family.

The rates of the commands (``u_cmd'``, ``theta_cmd'``, ``psi_cmd'``) are total time derivatives
along the controller's model with zero model force (:func:`.model.controller_model_rhs` at
``what = 0``) and the reference jet, with the guidance states moving at their own rates (§2);
none of them contains ``tau``, so every law is explicit (``G = 0``, ``det(I - G) = 1``). In the
ocean loop the controller sees the measured plant state (:func:`.closed_loop.seen_by_controller`);
the baseline states are its own, never measured.
"""
from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from .closed_loop import actuator_rhs, applied_inputs, loop_quantities, seen_by_controller
from .closed_loop import recorded_quantities as paper_quantities
from .model import (
    controller_model_rhs,
    f_terms,
    plant_rhs,
    plant_rhs_in_current,
    rotation,
    total_derivative,
)
from .reference import reference_quantities
from .symbols import symbols

__all__ = ["BASELINE_FAMILIES", "GUIDANCE", "AUTOPILOTS", "NAN_OUTPUTS", "PVS", "BaselineDesign", "ssa",
           "track_errors", "guidance", "speed_command", "command_rates", "anti_windup", "autopilots",
           "pvs_depth_loop", "pvs_autopilots", "sat", "controller_rhs", "recorded_quantities",
           "recorded_quantities_of"]

#: The family of PythonVehicleSimulator's REMUS 100 autopilots on the fins (docs/baselines.md §2.5).
PVS = "pvs_autopilots"
#: The baseline controller families (docs/baselines.md, table).
BASELINE_FAMILIES = ("los_pid", "ilos_pid", "alos_smc", PVS)
#: Each family's guidance (§1.2-1.3; ``pvs_autopilots``: LOS in heading, the reference's depth, §2.5) and
#: autopilots of pitch and heading (§2.2-2.3, §2.5).
GUIDANCE = {"los_pid": "los", "ilos_pid": "ilos", "alos_smc": "alos", PVS: "los"}
AUTOPILOTS = {"los_pid": "pid", "ilos_pid": "pid", "alos_smc": "smc", PVS: "pvs"}
#: The recorded outputs a baseline does not have (docs/baselines.md §4): NaN.
NAN_OUTPUTS = ("alpha_d", "beta_d", "e_alpha", "e_beta", "alpha_d_dot", "beta_d_dot", "V5")


@dataclass(frozen=True)
class BaselineDesign:
    """One baseline controller of the SymPy derivation (docs/baselines.md).

    Parameters
    ----------
    family : {"los_pid", "ilos_pid", "alos_smc", "pvs_autopilots"}
        :data:`BASELINE_FAMILIES`. ``pvs_autopilots`` commands the REMUS 100's fins directly
        (docs/baselines.md §2.5): its loop is :class:`.remus100_closed_loop.Remus100Design` with
        ``inputs="fins"``, in still water (the REMUS loop's environment).
    environment : {"still", "ocean"}
        The closed loop, as :class:`.controller.Design`: still water and the true state, or the
        plant in a current, the controller on the measured state and first-order actuators.
    """

    family: str = "los_pid"
    environment: str = "still"

    def __post_init__(self):
        for name, allowed in (("family", BASELINE_FAMILIES), ("environment", ("still", "ocean"))):
            if getattr(self, name) not in allowed:
                raise ValueError(f"BaselineDesign.{name}={getattr(self, name)!r}; allowed: {allowed}")


def ssa(a):
    """The smallest signed angle ``atan2(sin a, cos a)`` (docs/baselines.md, notation)."""
    return sp.atan2(sp.sin(a), sp.cos(a))


def track_errors():
    """``(e_along, e_cross, e_vertical) = R(theta_p, psi_p)^T (p - p_d)`` (docs/baselines.md §1.1).

    ``psi_p = atan2(y_d', x_d')``, ``theta_p = -atan(z_d' / v_t)`` (Eq. 5), ``R = R_z R_y`` of
    Eq. (3); in plain symbols (the true position).

    Returns
    -------
    sympy.Matrix
        3x1.
    """
    s = symbols()
    xd1, yd1, zd1 = s.jet[1]
    psi_p = sp.atan2(yd1, xd1)
    theta_p = -sp.atan(zd1 / sp.sqrt(xd1**2 + yd1**2))
    dp = sp.Matrix([s.x - s.x_d, s.y - s.y_d, s.z - s.z_d])
    return rotation(theta_p, psi_p).T * dp


@lru_cache(maxsize=None)
def _guidance(kind):
    s = symbols()
    ref = reference_quantities()
    _, e_cross, e_vertical = track_errors()
    dh, dv = s.los_delta_h, s.los_delta_v
    rates = {}
    if kind == "los":
        psi_cmd = ref["psi_d"] - sp.atan(e_cross / dh)
        theta_cmd = ref["theta_d"] + sp.atan(e_vertical / dv)
    elif kind == "ilos":
        lead_h = e_cross + s.ilos_kappa_h * s.ilos_y
        lead_v = e_vertical + s.ilos_kappa_v * s.ilos_z
        psi_cmd = ref["psi_d"] - sp.atan(lead_h / dh)
        theta_cmd = ref["theta_d"] + sp.atan(lead_v / dv)
        rates[s.ilos_y] = dh * e_cross / (dh**2 + lead_h**2)
        rates[s.ilos_z] = dv * e_vertical / (dv**2 + lead_v**2)
    elif kind == "alos":
        psi_cmd = ref["psi_d"] - s.crab_h - sp.atan(e_cross / dh)
        theta_cmd = ref["theta_d"] + s.crab_v + sp.atan(e_vertical / dv)
        rates[s.crab_h] = s.alos_gamma_h * dh * e_cross / sp.sqrt(dh**2 + e_cross**2)
        rates[s.crab_v] = s.alos_gamma_v * dv * e_vertical / sp.sqrt(dv**2 + e_vertical**2)
    else:
        raise ValueError(f"unknown guidance {kind!r}; allowed: {sorted(set(GUIDANCE.values()))}")
    return theta_cmd, psi_cmd, rates


def pvs_depth_loop():
    """PythonVehicleSimulator's depth autopilot, the outer loop of the depth -> pitch cascade
    (docs/baselines.md §2.5): the depth command ``z_cmd = z_d`` (the reference's depth), low-passed
    to ``z_f`` (state ``depth_cmd_filtered``), ``z_f' = omega_z (z_cmd - z_f)``, the integral
    ``int_depth' = z - z_f`` and the pitch command ``theta_d = Kp_z ((z - z_f) + int_depth / T_z)``.

    Returns
    -------
    tuple
        ``(theta_d, rates)``, ``rates`` the dict ``{depth_cmd_filtered: .., int_depth: ..}``; plain
        symbols.
    """
    s = symbols()
    z_f = s.depth_cmd_filtered
    theta_d = s.pvs_kp_z * ((s.z - z_f) + s.int_depth / s.pvs_t_z)
    return theta_d, {z_f: s.pvs_omega_z * (s.z_d - z_f), s.int_depth: s.z - z_f}


def guidance(family):
    """The pitch and heading commands of a family and the rates of its guidance states.

    LOS: ``psi_cmd = psi_p - atan(e_cross / Delta_h)``, ``theta_cmd = theta_p + atan(e_vertical /
    Delta_v)``; integral LOS: the track errors plus ``kappa`` times the states ``ilos_y``,
    ``ilos_z``; adaptive LOS: the crab-angle estimates ``crab_h`` (subtracted from the heading)
    and ``crab_v`` (added to the pitch) (docs/baselines.md §1.2-1.3). ``pvs_autopilots`` (§2.5):
    the LOS heading command, and as the pitch command the depth loop's ``theta_d``
    (:func:`pvs_depth_loop`, whose states are its "guidance states" here).

    Returns
    -------
    tuple
        ``(theta_cmd, psi_cmd, rates)`` in plain symbols (the true state), ``rates`` a dict
        guidance state -> rate (empty for LOS).
    """
    theta_cmd, psi_cmd, rates = _guidance(GUIDANCE[family])
    if family == PVS:
        theta_cmd, rates = pvs_depth_loop()
    return theta_cmd, psi_cmd, dict(rates)


def speed_command():
    """``u_cmd = u_ff - k_s e_along / sqrt(1 + (e_along / Delta_s)^2)``, ``u_ff = [R(theta, psi)^T
    p_d']_x`` (docs/baselines.md §1.4), in plain symbols."""
    s = symbols()
    e_along = track_errors()[0]
    u_ff = (rotation().T * sp.Matrix(s.jet[1]))[0]
    return u_ff - s.speed_k * e_along / sp.sqrt(1 + (e_along / s.speed_delta) ** 2)


@lru_cache(maxsize=None)
def _rates(family):
    s = symbols()
    theta_cmd, psi_cmd, guidance_rates = guidance(family)
    # the controller's model with no disturbance estimate (docs/baselines.md §2)
    model = {k: v.xreplace({w: sp.Integer(0) for w in s.what}) for k, v in controller_model_rhs().items()}
    along = {**model, **{b: sp.Integer(0) for b in s.baseline}, **guidance_rates}
    rates = total_derivative(sp.Matrix([speed_command(), theta_cmd, psi_cmd]), along)
    leaked = rates.free_symbols & set(s.tau + s.what + s.omega)
    assert not leaked, f"the command rates of {family} depend on {sorted(map(str, leaked))}"
    return tuple(rates)


def command_rates(family):
    """``(u_cmd', theta_cmd', psi_cmd')``: total time derivatives along the controller's model (no
    disturbance, no estimate) and the reference jet, the guidance states at their own rates
    (docs/baselines.md §2); free of ``tau`` (asserted). Plain symbols."""
    return _rates(family)


def anti_windup(rate, tau, tau_max, saturated=None):
    """Conditional integration (docs/baselines.md §2.4): ``0`` where ``|tau| > tau_max`` (or the flag
    ``saturated`` is 1: the axis's actuator asked beyond its magnitude, on the REMUS 100's fins) and
    ``tau * rate < 0`` (integrating would push the command further beyond its limit), else
    ``rate``; ``tau`` is the axis's commanded (unlimited) input."""
    beyond = sp.Abs(tau) > tau_max
    if saturated is not None:
        beyond = sp.Or(beyond, sp.Eq(saturated, 1))
    return sp.Piecewise((sp.Integer(0), sp.And(beyond, tau * rate < 0)), (rate, True))


def _pid(family, f_q, f_r):
    """PID pitch and heading (docs/baselines.md §2.2)."""
    s = symbols()
    theta_cmd, psi_cmd, _ = guidance(family)
    _, theta_cmd_dot, psi_cmd_dot = command_rates(family)
    e_theta = s.theta - theta_cmd
    e_psi = ssa(s.psi - psi_cmd)
    q_t, r_t = theta_cmd_dot, sp.cos(s.theta) * psi_cmd_dot
    e_q, e_r = s.q - q_t, s.r - r_t
    reg_q = s.pid_kp_theta * e_theta + s.pid_kd_theta * e_q + s.pid_ki_theta * s.int_theta
    reg_r = s.pid_kp_psi * e_psi + s.pid_kd_psi * e_r + s.pid_ki_psi * s.int_psi
    return {"tau_q": s.m55 * (-f_q - reg_q), "tau_r": s.m66 * (-f_r - reg_r),
            "e_theta": e_theta, "e_psi": e_psi, "q_d": q_t, "r_d": r_t, "e_q": e_q, "e_r": e_r,
            "q_d_dot": sp.Integer(0), "r_d_dot": sp.Integer(0), "regulated_q": reg_q, "regulated_r": reg_r,
            "reference_rhs": {}}


def _reference_model(cmd, x, x_dot, x_acc, omega, zeta):
    """Third-order reference model, Fossen 2021 eq. (12.10), the error wrapped (docs/baselines.md §2.3)."""
    jerk = omega**3 * ssa(cmd - x) - (2 * zeta + 1) * omega * x_acc - (2 * zeta + 1) * omega**2 * x_dot
    return {x: x_dot, x_dot: x_acc, x_acc: jerk}


def _smc(family, f_q, f_r):
    """Integral sliding mode behind the reference models (docs/baselines.md §2.3)."""
    s = symbols()
    theta_cmd, psi_cmd, _ = guidance(family)
    e_theta = s.theta - s.theta_ref
    e_psi = ssa(s.psi - s.psi_ref)
    e_q, e_r = s.q - s.theta_ref_rate, s.r - s.psi_ref_rate
    lt, lp = s.smc_lambda_theta, s.smc_lambda_psi
    s_q = e_q + 2 * lt * e_theta + lt**2 * s.int_theta
    s_r = e_r + 2 * lp * e_psi + lp**2 * s.int_psi
    reg_q = 2 * lt * e_q + lt**2 * e_theta + s.smc_kd_theta * s_q + s.smc_k_theta * sp.tanh(s_q / s.smc_phi_theta)
    reg_r = 2 * lp * e_r + lp**2 * e_psi + s.smc_kd_psi * s_r + s.smc_k_psi * sp.tanh(s_r / s.smc_phi_psi)
    reference = _reference_model(theta_cmd, s.theta_ref, s.theta_ref_rate, s.theta_ref_acc,
                                 s.ref_omega_theta, s.ref_zeta_theta)
    reference.update(_reference_model(psi_cmd, s.psi_ref, s.psi_ref_rate, s.psi_ref_acc,
                                      s.ref_omega_psi, s.ref_zeta_psi))
    return {"tau_q": s.m55 * (s.theta_ref_acc - f_q - reg_q), "tau_r": s.m66 * (s.psi_ref_acc - f_r - reg_r),
            "e_theta": e_theta, "e_psi": e_psi, "q_d": s.theta_ref_rate, "r_d": s.psi_ref_rate,
            "e_q": e_q, "e_r": e_r, "q_d_dot": s.theta_ref_acc, "r_d_dot": s.psi_ref_acc,
            "regulated_q": reg_q, "regulated_r": reg_r, "reference_rhs": reference}


def sat(x):
    """``sat(x) = min(max(x, -1), 1)`` (docs/baselines.md §2.5; PVS's ``integralSMC``)."""
    return sp.Min(sp.Max(x, -1), 1)


def _pvs(family, f_q, f_r):
    """PythonVehicleSimulator's REMUS 100 autopilots on the fins (docs/baselines.md §2.5): the fin angles.

    No model compensation (``f_q``, ``f_r`` are not read): the pitch PID of the depth cascade gives the
    stern planes, the integral sliding mode on the Nomoto model ``r' = (K delta_r - r) / T`` behind the
    rate-limited heading reference model gives the rudder.
    """
    s = symbols()
    theta_d, psi_cmd, _ = guidance(family)
    # depth -> pitch -> stern planes
    e_theta = ssa(s.theta - theta_d)
    delta_s = s.pvs_kp_theta * e_theta + s.pvs_kd_theta * s.q + s.pvs_ki_theta * s.int_theta + s.pvs_k_w * s.w
    # heading: integral sliding mode on the Nomoto model
    lam = s.pvs_lambda
    e_psi = ssa(s.psi - s.psi_ref)
    e_r = s.r - s.psi_ref_rate
    sigma = e_r + 2 * lam * e_psi + lam**2 * s.int_psi
    r_r = s.psi_ref_rate - 2 * lam * e_psi - lam**2 * s.int_psi
    r_r_dot = s.psi_ref_acc - 2 * lam * e_r - lam**2 * e_psi
    delta_r = (s.pvs_nomoto_t * r_r_dot + r_r - s.pvs_kd * sigma - s.pvs_k_sigma * sat(sigma / s.pvs_phi)) \
        / s.pvs_nomoto_k
    # the reference model of §2.3, its rate stopped where it would push beyond +-r_max
    reference = _reference_model(psi_cmd, s.psi_ref, s.psi_ref_rate, s.psi_ref_acc, s.pvs_ref_omega,
                                 s.pvs_ref_zeta)
    limited = sp.And(sp.Abs(s.psi_ref_rate) >= s.pvs_r_max, s.psi_ref_acc * s.psi_ref_rate > 0)
    reference[s.psi_ref_rate] = sp.Piecewise((sp.Integer(0), limited), (s.psi_ref_acc, True))
    return {"delta_s": delta_s, "delta_r": delta_r, "e_theta": e_theta, "e_psi": e_psi, "sigma": sigma,
            "r_r": r_r, "r_r_dot": r_r_dot, "theta_cmd": theta_d,
            # PVS's pitch loop has no rate target; the heading's is the reference model's rate (§2.5, §4)
            "q_d": sp.Integer(0), "r_d": s.psi_ref_rate, "e_q": s.q, "e_r": e_r,
            "q_d_dot": sp.Integer(0), "r_d_dot": s.psi_ref_acc,
            "regulated_q": delta_s, "regulated_r": delta_r, "reference_rhs": reference}


@lru_cache(maxsize=None)
def _autopilots(family):
    s = symbols()
    f_u, f_q, f_r = f_terms()
    u_cmd = speed_command()
    u_cmd_dot = command_rates(family)[0]
    e_u = s.u - u_cmd
    reg_u = s.pid_kp_u * e_u + s.pid_ki_u * s.int_u
    out = {"tau_u": s.m11 * (u_cmd_dot - f_u - reg_u), "u_d": u_cmd, "u_d_dot": u_cmd_dot, "e_u": e_u,
           "regulated_u": reg_u}
    out.update({"smc": _smc, "pid": _pid, "pvs": _pvs}[AUTOPILOTS[family]](family, f_q, f_r))
    if family == PVS:
        # the fins are commanded directly: the generalised forces are the REMUS loop's
        # (.remus100_closed_loop), from these commands through the actuator maps
        out["commands"] = sp.ImmutableMatrix([out["tau_u"], out["delta_s"], out["delta_r"]])
        out["tau"] = sp.ImmutableMatrix([sp.nan] * 3)
        # the surge integrator as every baseline's (§2.4, against the PI surge's own command); PVS's
        # integrators have no anti-windup (§2.5)
        out["windup"] = {s.int_u: (e_u, out["tau_u"], s.tau_max_u)}
        out["integrator_rhs"] = {s.int_u: anti_windup(*out["windup"][s.int_u]),
                                 s.int_theta: out["e_theta"], s.int_psi: out["e_psi"]}
        return out
    out["tau"] = sp.ImmutableMatrix([out["tau_u"], out["tau_q"], out["tau_r"]])
    integrators = ((s.int_u, e_u), (s.int_theta, out["e_theta"]), (s.int_psi, out["e_psi"]))
    # the integrators with anti-windup: state -> (rate, the axis's command, its limit)
    out["windup"] = {i: (e, tau, t_max) for (i, e), tau, t_max in zip(integrators, out["tau"], s.tau_max)}
    out["integrator_rhs"] = {i: anti_windup(*args) for i, args in out["windup"].items()}
    return out


def autopilots(family):
    """The autopilots of a family and what they record, in plain symbols (the true state).

    PI surge ``tau_u = m11 (u_cmd' - f_u - Kp_u e_u - Ki_u int_u)`` (§2.1) and, for ``los_pid``
    and ``ilos_pid``, the PID pitch and heading of §2.2 (rate targets ``q_t = theta_cmd'``,
    ``r_t = cos(theta) psi_cmd'``), for ``alos_smc`` the integral sliding mode of §2.3 behind the
    reference models; the integrators with the anti-windup of §2.4.

    Returns
    -------
    dict
        ``tau`` (3x1, explicit), ``tau_u, tau_q, tau_r``, ``u_d`` (u_cmd), ``q_d, r_d`` (the rate
        targets), ``u_d_dot`` (u_cmd'), ``q_d_dot, r_d_dot`` (the fed-forward acceleration, 0 for
        PID), ``e_u, e_q, e_r`` (rate errors), ``e_theta, e_psi`` (the autopilots' attitude
        errors), ``regulated_u, regulated_q, regulated_r`` (the corrective accelerations),
        ``reference_rhs`` and ``integrator_rhs`` (state -> rate), ``windup`` (the integrators with
        anti-windup: state -> the arguments of :func:`anti_windup`). ``pvs_autopilots``:
        :func:`pvs_autopilots`.
    """
    return dict(_autopilots(family))


def pvs_autopilots():
    """PythonVehicleSimulator's REMUS 100 autopilots on the fins (docs/baselines.md §2.5), in plain symbols.

    Depth -> pitch -> stern planes: ``theta_d`` of :func:`pvs_depth_loop`, ``e_theta = ssa(theta -
    theta_d)``, ``delta_s = Kp_theta e_theta + Kd_theta q + Ki_theta int_theta + K_w w``,
    ``int_theta' = e_theta``. Heading: ``e_psi = ssa(psi - psi_ref)``, ``e_r = r - psi_ref_rate``,
    ``sigma = e_r + 2 lambda e_psi + lambda^2 int_psi``, ``r_r = psi_ref_rate - 2 lambda e_psi -
    lambda^2 int_psi``, ``r_r' = psi_ref_acc - 2 lambda e_r - lambda^2 e_psi``, ``delta_r = (T r_r' +
    r_r - K_d sigma - K_sigma sat(sigma / phi)) / K``, ``int_psi' = e_psi``, behind the reference model
    of §2.3 on the LOS heading command whose ``psi_ref_rate' = 0`` where ``|psi_ref_rate| >= r_max``
    and ``psi_ref_acc psi_ref_rate > 0``. Surge: the speed law and PI surge of §1.4, §2.1 (``tau_u``,
    ``int_u`` with the anti-windup of §2.4). No anti-windup on PVS's integrators.

    Returns
    -------
    dict
        The keys of :func:`autopilots` (``tau`` NaN: the forces are the REMUS loop's), plus
        ``commands`` (``tau_u, delta_s, delta_r``: the surge force for the propeller's allocation,
        the stern-plane and rudder angles as commanded, unlimited), ``delta_s``, ``delta_r``,
        ``sigma``, ``r_r``, ``r_r_dot`` and ``theta_cmd`` (the depth loop's ``theta_d``).
    """
    return autopilots(PVS)


def controller_rhs(design, saturated=None):
    """The rates of the baseline states (docs/baselines.md §1-§3), on the state the controller sees.

    The integrators (with anti-windup), the family's guidance states and (``alos_smc``) its
    reference models; every other baseline state stays where it starts. ``saturated`` (integrator
    state -> flag symbol): the anti-windup of those integrators also stops where the flag is 1 (the
    REMUS 100's fins, docs/baselines.md §2.4).
    """
    s = symbols()
    law = autopilots(design.family)
    _, _, guidance_rates = guidance(design.family)
    rhs = {b: sp.Integer(0) for b in s.baseline}
    rhs.update(law["integrator_rhs"])
    rhs.update({i: anti_windup(*law["windup"][i], flag) for i, flag in (saturated or {}).items()})
    rhs.update(guidance_rates)
    rhs.update(law["reference_rhs"])
    return {k: seen_by_controller(sp.sympify(v), design) for k, v in rhs.items()}


@lru_cache(maxsize=None)
def _quantities(design):
    s = symbols()
    law = autopilots(design.family)
    theta_cmd, psi_cmd, _ = guidance(design.family)
    seen = lambda e: seen_by_controller(e, design)  # noqa: E731
    out = loop_quantities(design.environment)
    if design.family == PVS:
        return _pvs_quantities(design, law, out)
    out.update({k: seen(law[k]) for k in ("e_u", "e_q", "e_r", "u_d", "q_d", "r_d", "u_d_dot", "q_d_dot",
                                         "r_d_dot", "tau", "regulated_u", "regulated_q", "regulated_r")})
    out["q_d_dot_used"], out["r_d_dot_used"] = out["q_d_dot"], out["r_d_dot"]
    out["G"] = sp.ImmutableMatrix.zeros(3, 3)
    out["det"] = sp.Integer(1)
    out.update({k: sp.nan for k in NAN_OUTPUTS})
    out["attitude_commands"] = sp.ImmutableMatrix([seen(theta_cmd), seen(psi_cmd)])
    plant = plant_rhs_in_current if design.environment == "ocean" else plant_rhs
    rhs = dict(plant(applied_inputs(environment=design.environment), own_parameters=True))
    rhs.update({k: sp.Integer(0) for k in s.S + s.what + s.filter})
    rhs.update(actuator_rhs(environment=design.environment))
    rhs.update(controller_rhs(design))
    out["rhs"] = rhs
    return out


def _pvs_quantities(design, law, out):
    """The controller's part of the ``pvs_autopilots`` loop (docs/baselines.md §2.5, §4): its loop is the
    REMUS 100's with its fins (:mod:`.remus100_closed_loop`), which adds the plant, the allocation of the
    commands and the forces (``tau`` is NaN here)."""
    s = symbols()
    theta_cmd, psi_cmd, _ = guidance(design.family)
    seen = lambda e: seen_by_controller(sp.sympify(e), design)  # noqa: E731  (the REMUS loop with sensors)
    out.update({k: seen(law[k]) for k in ("e_u", "e_q", "e_r", "u_d", "q_d", "r_d", "u_d_dot", "q_d_dot", "r_d_dot",
                                          "tau", "regulated_u", "regulated_q", "regulated_r")})
    out["commands"] = seen(law["commands"])
    out["q_d_dot_used"], out["r_d_dot_used"] = out["q_d_dot"], out["r_d_dot"]
    out["G"] = sp.ImmutableMatrix.zeros(3, 3)
    out["det"] = sp.Integer(1)
    out.update({k: sp.nan for k in NAN_OUTPUTS})
    out["attitude_commands"] = sp.ImmutableMatrix([seen(theta_cmd), seen(psi_cmd)])
    # only the controller's states: the plant is the REMUS 100's
    rhs = {k: sp.Integer(0) for k in s.S + s.what + s.filter}
    rhs.update(controller_rhs(design))
    out["rhs"] = rhs
    return out


def recorded_quantities(design):
    """Every quantity the simulation records or integrates, for a baseline (docs/baselines.md §4).

    Parameters
    ----------
    design : BaselineDesign

    Returns
    -------
    dict
        The keys of :func:`.closed_loop.recorded_quantities`: the quantities of
        :func:`.closed_loop.loop_quantities` (true tracking errors, inputs, current, measured
        state, track errors); ``u_d, q_d, r_d`` (u_cmd and the rate targets), ``e_u, e_q, e_r``,
        ``u_d_dot, q_d_dot, r_d_dot`` and ``q_d_dot_used, r_d_dot_used`` (:func:`autopilots`),
        ``tau`` (explicit), ``G = 0``, ``det = 1``, ``regulated_*``, ``attitude_commands``
        (``theta_cmd, psi_cmd``), all as the controller sees them; ``sp.nan`` for
        :data:`NAN_OUTPUTS`; ``rhs`` over every state: the plant driven by the applied inputs, the
        actuators, the baseline states (:func:`controller_rhs`) and the paper's regulator,
        estimates and command filters at rest. ``tau_applied`` is in the symbols ``tau``: evaluate
        at ``tau``. ``pvs_autopilots`` (docs/baselines.md §2.5): ``commands`` (``tau_u, delta_s,
        delta_r``), ``tau`` NaN, ``theta_cmd`` the depth loop's ``theta_d``, and ``rhs`` over the
        controller's states only (its plant, allocation and forces are :mod:`.remus100_closed_loop`'s).
    """
    if not isinstance(design, BaselineDesign):
        raise TypeError(f"not a BaselineDesign: {design!r}")
    return dict(_quantities(design))


def recorded_quantities_of(design):
    """The recorded quantities of any law: a baseline's (:func:`recorded_quantities`), or the paper's
    (:func:`.closed_loop.recorded_quantities` of a family name or a :class:`.controller.Design`)."""
    return recorded_quantities(design) if isinstance(design, BaselineDesign) else paper_quantities(design)

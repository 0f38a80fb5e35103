"""Closed loop as CasADi Functions: right-hand side, RK4 step, control, outputs.

Every function takes the full parameter vector (``layout.PARAM_NAMES``) and
the exogenous signal (``layout.EXO_NAMES``) as inputs, so that changing a
number, a reference or a disturbance never needs regeneration.  The same
Functions are code-generated to C (``derivation.codegen``) and evaluated
in-process by the runtime's fallback backend and by the tests.

One builder for every plant (``LawOptions.plant``): the paper's 5-DOF
vehicle (Eq. 3-4) or the REMUS 100 six-DOF plant (docs/remus100.md), each a
variant family with its own vectors (``layout.FAMILY_LAYOUTS``); the
controller is ``build_controller``'s in both.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from . import baseline, layout, model, remus100
from .controller import LawOptions, build_controller

#: Names of the generated functions of one variant, in generation order (and the order of
#: ``auvsim.manifest.KIND_INDEX`` and of the kinds in ``auvsim/core/_core.c``).
FUNCTION_KINDS = ("rhs", "step", "control", "outputs", "step_record", "aux")


@dataclass
class ClosedLoop:
    """The symbolic closed loop of one controller variant.

    Attributes
    ----------
    x, exo, p, hold : SX
        Symbols of the state, exogenous signal, parameters and hold input.
    x_dot : SX
        Closed-loop right-hand side.
    quantities : dict of SX
        Everything returned by :func:`build_controller`, plus tau_applied, V5, E.
    layouts : dict of layout.VectorLayout
        The vectors of the variant's family (``layout.FAMILY_LAYOUTS``).
    """

    x: ca.SX
    exo: ca.SX
    p: ca.SX
    hold: ca.SX
    x_dot: ca.SX
    quantities: dict
    layouts: dict = None


def _named(symbols, names):
    return {n: symbols[i] for i, n in enumerate(names)}


def build_law(state, jet, vehicle_model, params, tau_max, options):
    """The controller of ``options.family``: the paper's law (``build_controller``) or a baseline
    (``baseline.build_baseline``), with the rates of the baseline states (zero in the paper's law)."""
    if options.family == "paper":
        q = build_controller(state, jet, vehicle_model, {n: params[n] for n in layout.CONTROLLER_PARAMS}, options)
        q["baseline_dot"] = ca.SX.zeros(len(layout.BASELINE_STATES))
        q["attitude_commands"] = ca.vertcat(q["theta_d"], q["psi_d"])
        return q
    return baseline.build_baseline(state, jet, vehicle_model, {n: params[n] for n in layout.BASELINE_PARAMS},
                                   tau_max, options)


def build_closed_loop(options=LawOptions()):
    """Assemble plant (Eq. 3-4, in a current), controller, estimator, sensors and actuators into
    x' = f(x, exo, p, hold) (docs/environment.md).

    The controller sees the plant state through ``hold``'s measurement when
    its flag is set (sampled, noisy, held by the C loop), the true state
    otherwise; its output passes the zero-order hold, the actuators (lag and
    rate limit, when on) and the magnitude limits of Assumption 1.  With no
    current, no measurement and no actuators every added term is an exact zero
    or an exact selection, so the trajectories are those of the plain loop bit
    for bit.

    ``options.plant = "remus100"``: :func:`remus100_closed_loop`.

    This function is long because it wires the loop's pieces in one pass, in the order of the signal
    (measurement, law, hold, actuators, limits, plant in the current, estimator); the order of the
    SX operations is the generated code's.
    """
    if options.plant == "remus100":
        return remus100_closed_loop(options)
    x = ca.SX.sym("x", len(layout.STATE))
    exo = ca.SX.sym("exo", len(layout.EXO))
    p = ca.SX.sym("p", len(layout.PARAM))
    hold = ca.SX.sym("hold", len(layout.HOLD))
    state = _named(x, layout.STATE_NAMES)
    params = _named(p, layout.PARAM_NAMES)
    plant = {n: params[f"plant_{n}"] for n in layout.VEHICLE_PARAMS}
    vehicle_model = {n: params[f"model_{n}"] for n in layout.VEHICLE_PARAMS}
    gains = {n: params[n] for n in layout.CONTROLLER_PARAMS}
    jet = exo[layout.EXO.slice("jet")]
    omega = exo[layout.EXO.slice("disturbance")]
    disturbance = _named(omega, layout.DISTURBANCE_NAMES)
    current = exo[layout.EXO.slice("current")]
    tau_max = ca.vertcat(*(params[n] for n in layout.LIMIT_PARAMS))

    # The controller is built on symbols of the plant state it sees, then given either the
    # held measurement or the true state (an exact selection).
    plant_names = layout.STATE.group_names("plant")
    seen = ca.SX.sym("seen", len(plant_names))
    controller_state = dict(state, **_named(seen, plant_names))
    q = build_law(controller_state, jet, vehicle_model, params, tau_max, options)
    ocean = options.environment == "ocean"
    if ocean:
        measuring = hold[layout.HOLD.index("measuring")] > 0.5
        x_seen = ca.if_else(measuring, hold[layout.HOLD.slice("measured")], x[layout.STATE.slice("plant")])
    else:
        x_seen = x[layout.STATE.slice("plant")]
    q = _substituted(q, seen, x_seen)
    _scalars(q)

    # Zero-order hold of the command (within its limits), then the vehicle: actuators, limits, plant.
    tau_hold = ca.fmin(ca.fmax(q["tau"], -tau_max), tau_max)
    demand = ca.if_else(hold[layout.HOLD.index("hold")] > 0.5, hold[layout.HOLD.slice("tau")], q["tau"])
    v = paper_plant(x, demand, exo, params, tau_max, ocean)
    x_dot = ca.vertcat(*layout.STATE.tile({
        "pose": v["pose_dot"],
        "velocity": v["velocity_dot"],
        "regulator": q["S_dot"],
        "estimate": q["what_dot"],
        "filter": q["filter_dot"],
        "actuator": v["actuator_dot"],
        "baseline": q["baseline_dot"],
    }, size=lambda e: e.numel()))
    theta, psi = state["theta"], state["psi"]
    tau_applied, nu_c, nu_r = v["tau_applied"], v["current_body"], v["relative_velocity"]

    # The true tracking errors (what the controller sees may be measured).
    R = model.rotation(theta, psi)
    e_true = ca.mtimes(R.T, x[layout.STATE.slice("position")] - jet[layout.JET.slice("p_d0")])

    V = _lyapunov(q, state, gains, disturbance, {"u": plant["m11"], "q": plant["m55"], "r": plant["m66"]}, options)

    q.update(
        tau_cmd=q["tau"],
        tau_hold=tau_hold,
        tau_demand=demand,
        tau_applied=tau_applied,
        tau_max=tau_max,
        theta=theta,
        V5=V,
        E=ca.sqrt(e_true[0] ** 2 + e_true[1] ** 2 + e_true[2] ** 2),
        e_x=e_true[0], e_y=e_true[1], e_z=e_true[2],
        e_theta=theta - q["theta_d"], e_psi=psi - q["psi_d"],
        current=current, current_body=nu_c, relative_velocity=nu_r[0:3], disturbance=omega,
        current_speed=ca.sqrt(ca.sumsqr(current)),
        measured=x_seen, measurement_error=x_seen - x[layout.STATE.slice("plant")],
        track_errors=baseline.path_frame_errors(x[layout.STATE.slice("position")], jet),
    )
    return ClosedLoop(x=x, exo=exo, p=p, hold=hold, x_dot=x_dot, quantities=q, layouts=layout.LAYOUTS)


def paper_plant(x, demand, exo, params, tau_max, ocean):
    """The paper vehicle's side of its loop: the actuators (a first-order lag with a rate limit, when
    ``actuator_on``; ocean loop only), the limits of Assumption 1, and the plant of Eq. (3)-(4) in the
    current of ``exo`` (still water unless ``ocean``; docs/environment.md), driven by ``demand``, the
    force the controller asks of the actuators after the zero-order hold.

    ``x``, ``exo``: the family's state and exogenous vectors (the plant reads its pose, velocity and
    actuator entries, the disturbance and the current); ``params``: the parameters by name.  Returns the
    rates of the pose, velocity and actuator groups, the applied force, and the current and the relative
    velocity in the body frame.  The closed loop (:func:`build_closed_loop`) and the exported plant
    (``derivation.export``) are both built on it, so their operations are the same."""
    plant = {n: params[f"plant_{n}"] for n in layout.VEHICLE_PARAMS}
    omega = exo[layout.EXO.slice("disturbance")]
    tau_act = x[layout.STATE.slice("actuator")]
    if ocean:
        actuators_on = params["actuator_on"] > 0.5
        T = ca.vertcat(*(params[f"actuator_T_{a}"] for a in "uqr"))
        rate = ca.vertcat(*(params[f"actuator_rate_{a}"] for a in "uqr"))
        act_dot = ca.if_else(actuators_on, ca.fmin(ca.fmax((demand - tau_act) / T, -rate), rate), ca.DM.zeros(3))
        produced = ca.if_else(actuators_on, tau_act, demand)
    else:  # ideal actuators: their states stay where they start
        act_dot, produced = ca.DM.zeros(3), demand
    tau_applied = ca.fmin(ca.fmax(produced, -tau_max), tau_max)

    theta, psi = x[layout.STATE.index("theta")], x[layout.STATE.index("psi")]
    nu = x[layout.STATE.slice("velocity")]
    if ocean:
        nu_dot, nu_c, nu_r = model.dynamics_in_current(
            plant, theta, psi, nu, tau_applied, omega, exo[layout.EXO.slice("current")],
            exo[layout.EXO.slice("current_rate")], exo[layout.EXO.slice("current_acceleration")])
    else:  # still water: Eq. (4) on the absolute velocity
        nu_dot, nu_c, nu_r = model.dynamics(plant, theta, nu, tau_applied, omega), ca.DM.zeros(3), nu
    return {"pose_dot": model.kinematics(theta, psi, nu), "velocity_dot": nu_dot, "actuator_dot": act_dot,
            "tau_applied": tau_applied, "current_body": nu_c, "relative_velocity": nu_r}


#: Controller quantities that are 1x1 and are used as scalars.
_SCALARS = ("e_x", "e_y", "e_z", "e_theta", "e_psi", "e", "e_u", "e_q", "e_r", "e_alpha", "e_beta", "u_d",
            "alpha_d", "beta_d", "q_d", "r_d", "theta_d", "psi_d", "v_t", "v_p", "decoupling_det")


def _substituted(q, seen, x_seen):
    """The law's expressions (``q``) with the symbols of the state it sees replaced by ``x_seen``, in one
    substitution (its entries that are not expressions are kept as they are)."""
    keys = [k for k, v in q.items() if isinstance(v, (ca.SX, ca.DM)) or hasattr(v, "numel")]
    shapes = {k: ca.SX(q[k]).shape for k in keys}
    flat = ca.substitute(ca.vertcat(*(ca.vec(ca.SX(q[k])) for k in keys)), seen, x_seen)
    out, offset = {k: v for k, v in q.items() if k not in shapes}, 0
    for k in keys:
        rows, cols = shapes[k]
        out[k] = ca.reshape(flat[offset:offset + rows * cols], rows, cols)
        offset += rows * cols
    return out


def _scalars(q):
    for k in _SCALARS:
        q[k] = q[k][0]


def _lyapunov(q, state, gains, disturbance, mass, options):
    """V5 (Eq. 14, 20, 26, 32, 39 with the weights c_i/(2 m_ii) of docs/law.md §7), in the controller's
    errors; the S term only where S is the regulator. ``mass``: the plant's m_11, m_55, m_66 by axis.
    A law that gives its own (a baseline's NaN: ``baseline.UNDEFINED``) keeps it."""
    if "V5" in q:
        return q["V5"]
    V = 0.5 * (q["e_x"] ** 2 + q["e_y"] ** 2 + q["e_z"] ** 2)
    V += 0.5 * (q["e_alpha"] ** 2 + q["e_beta"] ** 2)
    V += 0.5 * (q["e_u"] ** 2 + q["e_q"] ** 2 + q["e_r"] ** 2)
    if options.regulator == "bio":
        V += 0.5 * sum(state[f"S_{i}"] ** 2 / gains[f"B_{i}"] for i in "uqr")
    truth = {i: disturbance[f"omega_{i}"] for i in "uqr"}
    V += sum(gains[f"c_{i}"] / (2 * mass[i]) * (truth[i] - state[f"what_{i}"]) ** 2 for i in "uqr")
    return V


def _clip(value, bound):
    return ca.fmin(ca.fmax(value, -bound), bound)


def _fin_commands(q, params, nu_r, plant, magnitude):
    """The actuator commands of a law that gives fin angles (``q["fin_commands"]``: tau_u, delta_s,
    delta_r; docs/baselines.md §2.5), before and after the magnitude limits; sets ``q["tau"]`` to the
    forces (X, M, N) that the limited commands produce at the relative velocity ``nu_r``.

    The shaft speed is ``pvs_rpm`` where it is positive, else the propeller speed of the allocation
    for tau_u with the fins' drag at their commanded angles (``remus100.propeller_speed``)."""
    tau_u, delta_s, delta_r = (q["fin_commands"][i] for i in range(3))
    n = ca.if_else(params["pvs_rpm"] > 0, params["pvs_rpm"],
                   remus100.propeller_speed(tau_u, delta_s, delta_r, nu_r, plant))
    allocation = ca.vertcat(n, delta_s, delta_r)
    command = _clip(allocation, magnitude)
    forces = remus100.actuator_forces(command[0], command[2], command[1], nu_r, plant)
    q["tau"] = ca.vertcat(forces[0], forces[4], forces[5])
    return allocation, command


def remus100_closed_loop(options):
    """The paper's law on the REMUS 100 six-DOF plant (docs/remus100.md, docs/remus100_study.md §1).

    The law (:func:`build_controller`, the options of ``options``) reads the
    5-DOF part ``x, y, z, theta, psi, u, v, w, q, r`` of the plant's state
    (roll ``phi`` and its rate ``p`` are not controlled) and takes the
    controller's model from the ``model_*`` parameters (the paper's 5-DOF
    parameters derived from the six-DOF model, docs/remus100.md §6). Its
    command passes the zero-order hold and the limits of Assumption 1 as in
    the paper's loop, then:

    * ``inputs="forces"``: applied as the generalised forces ``(X, M, N) =
      (tau_u, tau_q, tau_r)``; the actuator states stay where they start;
    * ``inputs="fins"``: allocated to ``(n, delta_s, delta_r)`` by inverting
      the actuator maps at the current relative velocity
      (``remus100.allocation``), limited to ``|n| <= n_max``, ``|delta| <=
      delta_max``, and followed by the actuators ``a' = clip((c - a) / T,
      +-rate)``; the plant receives the six forces those actuators produce
      (``remus100.actuator_forces``: thrust, propeller roll torque, fin lift
      with its side forces, fin drag).

    The disturbance ``omega`` (u, v, w, q, r) acts as the forces ``(X, Y, Z,
    M, N)``; the current of the exogenous signal acts on the plant through its
    relative velocity (docs/remus100.md §3.1). The allocation is computed in
    both modes (in "forces" it is what the fins would need) and recorded.

    This function is long because, as :func:`build_closed_loop`, it wires the loop in one pass in
    the order of the signal, whose SX operations are the generated code's.
    """
    vectors = layout.FAMILY_LAYOUTS["remus100"]
    X, EXO, P, HOLD = vectors["state"], vectors["exo"], vectors["param"], vectors["hold"]
    x = ca.SX.sym("x", len(X))
    exo = ca.SX.sym("exo", len(EXO))
    p = ca.SX.sym("p", len(P))
    hold = ca.SX.sym("hold", len(HOLD))
    state = _named(x, X.names)
    params = _named(p, P.names)
    plant = {n: params[f"plant_{n}"] for n in layout.REMUS100_PARAMS}
    vehicle_model = {n: params[f"model_{n}"] for n in layout.VEHICLE_PARAMS}
    gains = {n: params[n] for n in layout.CONTROLLER_PARAMS}
    jet = exo[EXO.slice("jet")]
    omega = exo[EXO.slice("disturbance")]
    disturbance = _named(omega, layout.DISTURBANCE_NAMES)
    current = exo[EXO.slice("current")]
    current_rate = exo[EXO.slice("current_rate")]

    # The law on the 5-DOF part of the state (the builder reads its entries by name), built on symbols of the
    # plant state it sees, then given the held measurement where the sensors are on, else the true state (an
    # exact selection, as in the paper's loop).
    tau_max = ca.vertcat(*(params[n] for n in layout.LIMIT_PARAMS))
    plant_names = X.group_names("plant")
    seen = ca.SX.sym("seen", len(plant_names))
    q = build_law(dict(state, **_named(seen, plant_names)), jet, vehicle_model, params, tau_max, options)
    measuring = hold[HOLD.index("measuring")] > 0.5
    x_seen = ca.if_else(measuring, hold[HOLD.slice("measured")], x[X.slice("plant")])
    q = _substituted(q, seen, x_seen)
    _scalars(q)

    x_plant = x[X.slice("plant")]
    nu_r = remus100.relative_velocity(x_plant, current)
    magnitude = ca.vertcat(params["n_max"], params["delta_s_max"], params["delta_r_max"])
    if "fin_commands" in q:  # a law that commands the actuators itself (docs/baselines.md §2.5): no allocation
        allocation, command = _fin_commands(q, params, nu_r, plant, magnitude)
        tau_hold = demand = limited = q["tau"]  # no hold: sampled control is refused for such a law
    else:
        # Zero-order hold of the command, the limits of Assumption 1, then the allocation.
        tau_hold = _clip(q["tau"], tau_max)
        demand = ca.if_else(hold[HOLD.index("hold")] > 0.5, hold[HOLD.slice("tau")], q["tau"])
        limited = _clip(demand, tau_max)
        allocation = ca.vertcat(*remus100.allocation(limited[0], limited[1], limited[2], nu_r, plant))
        command = _clip(allocation, magnitude)
    saturated = [ca.fabs(allocation[j]) > magnitude[j] for j in range(3)]
    if "integrator_errors" in q and options.inputs == "fins":  # a baseline's anti-windup sees the fins too
        rates = baseline.integrator_rates(q, tau_max, saturated)
        q["baseline_dot"] = ca.vertcat(rates, q["baseline_dot"][3:])
    act = x[X.slice("actuator")]
    act_dot, produced, plant_dot = remus100_vehicle(x, exo, params, options.inputs,
                                                    command if options.inputs == "fins" else limited, nu_r)
    x_dot = ca.vertcat(*X.tile({
        "pose": plant_dot[0:6],
        "velocity": plant_dot[6:12],
        "regulator": q["S_dot"],
        "estimate": q["what_dot"],
        "filter": q["filter_dot"],
        "actuator": act_dot,
        "baseline": q["baseline_dot"],
    }, size=lambda e: e.numel()))

    # The true tracking errors in the frame of Eq. (6) (heading and pitch; the paper has no roll).
    theta, psi = state["theta"], state["psi"]
    e_true = ca.mtimes(model.rotation(theta, psi).T, x[X.slice("position")] - jet[layout.JET.slice("p_d0")])
    M = remus100.mass_matrix(plant)
    V = _lyapunov(q, state, gains, disturbance, {"u": M[0, 0], "q": M[4, 4], "r": M[5, 5]}, options)
    nu_c, _ = remus100.current_body(x_plant, current, current_rate)
    q.update(
        tau_cmd=q["tau"],
        tau_hold=tau_hold,
        tau_demand=demand,
        tau_applied=ca.vertcat(produced[0], produced[4], produced[5]),
        tau_max=tau_max,
        theta=theta,
        phi=state["phi"],
        V5=V,
        E=ca.sqrt(e_true[0] ** 2 + e_true[1] ** 2 + e_true[2] ** 2),
        e_x=e_true[0], e_y=e_true[1], e_z=e_true[2],
        e_theta=theta - q["theta_d"], e_psi=psi - q["psi_d"],
        current=current, current_body=nu_c, relative_velocity=nu_r[0:3], disturbance=omega,
        current_speed=ca.sqrt(ca.sumsqr(current)),
        allocation=allocation, actuator_command=command, actuator_output=act, produced=produced,
        saturated=ca.vertcat(*(ca.if_else(flag, 1, 0) for flag in saturated)),
        U_r=remus100.speed(nu_r),
        track_errors=baseline.path_frame_errors(x[X.slice("position")], jet),
        measured=x_seen, measurement_error=x_seen - x_plant,
    )
    return ClosedLoop(x=x, exo=exo, p=p, hold=hold, x_dot=x_dot, quantities=q, layouts=vectors)


def remus100_vehicle(x, exo, params, inputs, drive, nu_r):
    """The REMUS 100's side of its loop (docs/remus100.md): with ``inputs="fins"`` the actuators, lagged
    and rate-limited towards ``drive``, the commands ``(n, delta_s, delta_r)`` within their magnitude
    limits, and the forces they produce at the relative velocity ``nu_r``; with ``"forces"`` ``drive`` is
    the generalised force ``(X, M, N)`` within the limits of Assumption 1, applied as it is.  Then the
    six-DOF plant in the current of ``exo`` with the disturbance as forces.

    Returns the actuators' rates, the six produced forces and the plant's rates.  The closed loop
    (:func:`remus100_closed_loop`) and the exported plant (``derivation.export``) are both built on it."""
    X, EXO = layout.FAMILY_LAYOUTS["remus100"]["state"], layout.FAMILY_LAYOUTS["remus100"]["exo"]
    plant = {n: params[f"plant_{n}"] for n in layout.REMUS100_PARAMS}
    omega = exo[EXO.slice("disturbance")]
    act = x[X.slice("actuator")]
    if inputs == "fins":
        T = ca.vertcat(params["T_n"], params["T_delta_s"], params["T_delta_r"])
        rate = ca.vertcat(params["n_rate_max"], params["delta_s_rate_max"], params["delta_r_rate_max"])
        act_dot = _clip((drive - act) / T, rate)
        produced = remus100.actuator_forces(act[0], act[2], act[1], nu_r, plant)
    else:  # ideal generalised forces: the actuator states stay where they start
        act_dot = ca.DM.zeros(3)
        produced = remus100.ideal_forces(drive[0], drive[1], drive[2])
    loads = ca.vertcat(omega[0], omega[1], omega[2], 0, omega[3], omega[4])
    plant_dot = remus100.rhs(x[X.slice("plant")], exo[EXO.slice("current")], exo[EXO.slice("current_rate")],
                             produced + loads, plant, exo[EXO.slice("current_acceleration")])
    return act_dot, produced, plant_dot


def output_vector(cl, vector=None):
    """The named quantities of ``vector`` (a :class:`layout.VectorLayout`; default: the family's
    outputs) in its order.

    Every entry of the output, control and step-auxiliary layouts is found by
    name, so their order is the layout's alone.
    """
    vector = cl.layouts["output"] if vector is None else vector
    q = cl.quantities
    G = q["G"]
    values = dict(
        e_psi=ca.atan2(ca.sin(q["e_psi"]), ca.cos(q["e_psi"])),  # wrapped to (-pi, pi]
        G_qu=G[1, 0], G_qq=G[1, 1], G_qr=G[1, 2], G_ru=G[2, 0], G_rq=G[2, 1], G_rr=G[2, 2],
    )
    for j, axis in enumerate("uqr"):
        values[f"tau_{axis}_cmd"] = q["tau_cmd"][j]
        values[f"tau_{axis}_hold"] = q["tau_hold"][j]
        values[f"tau_{axis}_demand"] = q["tau_demand"][j]
        values[f"tau_{axis}"] = q["tau_applied"][j]
        values[f"regulated_{axis}"] = q["regulated"][j]
        values[f"beyond_{axis}"] = ca.if_else(ca.fabs(q["tau_cmd"][j]) > q["tau_max"][j], 1, 0)
    # vector quantities named by the entries of a layout group
    for quantity, names in (("disturbance", layout.DISTURBANCE_NAMES), ("current", layout.CURRENT_NAMES),
                            ("current_body", ("current_u", "current_v", "current_w")),
                            ("relative_velocity", ("u_r", "v_r", "w_r")),
                            ("measured", cl.layouts["hold"].group_names("measured")),
                            ("measurement_error", cl.layouts["step_aux"].group_names("measurement_error")),
                            ("allocation", layout.ALLOCATION_NAMES),
                            ("actuator_command", layout.ACTUATOR_COMMAND_NAMES),
                            ("actuator_output", layout.REMUS100_STEP_AUX.group_names("actuator_output")),
                            ("produced", layout.PRODUCED_NAMES), ("saturated", layout.SATURATION_NAMES),
                            ("track_errors", layout.TRACK_ERROR_NAMES),
                            ("attitude_commands", ("theta_cmd", "psi_cmd"))):
        if quantity in q:  # the quantities of the variant's family
            values.update({n: q[quantity][j] for j, n in enumerate(names)})
    return ca.vertcat(*(values[n] if n in values else q[n] for n in vector.names))


def build_functions(name, options, cse=True):
    """CasADi Functions of one variant, named ``auvsim_<name>_<kind>``.

    The vectors are those of the variant's family (``layout.FAMILY_LAYOUTS[options.plant]``).

    - ``rhs(x, exo, p, hold) -> x_dot``
    - ``step(x, exo0, exo_half, exo1, p, hold, h) -> (x_next, aux)``: one
      classical RK4 step; the controller is evaluated at every stage with the
      exogenous signal of that stage; ``aux`` (``layout.STEP_AUX_NAMES``) is
      taken at the first stage.
    - ``control(x, exo, p, hold) -> y`` (``layout.CONTROL_NAMES``), with the command hold off.
    - ``outputs(x, exo, p, hold) -> y`` (``layout.OUTPUT_NAMES``).
    - ``step_record(x, exo0, exo_half, exo1, p, hold, h) -> (x_next, aux, y)``:
      ``step`` and ``outputs`` at the step's start in one function, so that a
      recorded step shares the first stage's work with its outputs.
    - ``aux(x, exo, p, hold) -> aux``: the step's auxiliary output at one state
      (``layout.STEP_AUX_NAMES``; the loop's checks and the online metrics).
    """
    cl = build_closed_loop(options)
    # Outputs are dense: the generated C writes only structural nonzeros, and
    # the runtime's buffers are dense (G is structurally zero where the
    # derivatives are filtered, for instance).
    cl.x_dot = ca.densify(cl.x_dot)
    opts = {"cse": cse}
    prefix = f"{layout.PROJECT_PREFIX}_{name}"
    rhs = ca.Function(f"{prefix}_rhs", [cl.x, cl.exo, cl.p, cl.hold], [cl.x_dot],
                      ["x", "exo", "p", "hold"], ["x_dot"], opts)

    x0 = ca.SX.sym("x", cl.x.numel())
    e0, e1, e2 = (ca.SX.sym(n, cl.exo.numel()) for n in ("exo0", "exo_half", "exo1"))
    h = ca.SX.sym("h")
    k1 = rhs(x0, e0, cl.p, cl.hold)
    k2 = rhs(x0 + h / 2 * k1, e1, cl.p, cl.hold)
    k3 = rhs(x0 + h / 2 * k2, e1, cl.p, cl.hold)
    k4 = rhs(x0 + h * k3, e2, cl.p, cl.hold)
    x_next = x0 + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    aux_of = ca.Function(f"{prefix}_aux", [cl.x, cl.exo, cl.p, cl.hold],
                         [ca.densify(output_vector(cl, cl.layouts["step_aux"]))], ["x", "exo", "p", "hold"], ["aux"],
                         opts)
    aux = aux_of(x0, e0, cl.p, cl.hold)
    step = ca.Function(f"{prefix}_step", [x0, e0, e1, e2, cl.p, cl.hold, h], [x_next, aux],
                       ["x", "exo0", "exo_half", "exo1", "p", "hold", "h"], ["x_next", "aux"], opts)

    # the control at a sampling instant: the command hold off, the measurement hold as it is
    hold_flag = cl.hold[cl.layouts["hold"].index("hold")]
    control_y = ca.densify(ca.substitute(output_vector(cl, cl.layouts["control"]), hold_flag, ca.DM(0)))
    control = ca.Function(f"{prefix}_control", [cl.x, cl.exo, cl.p, cl.hold], [control_y],
                          ["x", "exo", "p", "hold"], ["y"], opts)
    outputs = ca.Function(f"{prefix}_outputs", [cl.x, cl.exo, cl.p, cl.hold], [ca.densify(output_vector(cl))],
                          ["x", "exo", "p", "hold"], ["y"], opts)
    step_record = ca.Function(
        f"{prefix}_step_record", [x0, e0, e1, e2, cl.p, cl.hold, h],
        [x_next, aux, outputs(x0, e0, cl.p, cl.hold)],
        ["x", "exo0", "exo_half", "exo1", "p", "hold", "h"], ["x_next", "aux", "y"], opts)
    return {"rhs": rhs, "step": step, "control": control, "outputs": outputs, "step_record": step_record,
            "aux": aux_of}

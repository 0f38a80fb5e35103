"""The controller and the plant of one variant as separate CasADi functions: what ``auvsim export`` writes as a
standalone C library and as FMUs (docs/export.md).

The closed loop of ``derivation.closed_loop`` integrates the plant and the controller's states in one RK4
step.  Here the two sides are cut apart where a vehicle cuts them:

* the **controller** reads the plant state it sees (``y``: the measurement, or on a simulator the true
  state), the reference's jet and its parameters, and has its own states ``xc`` (the regulator, the
  disturbance estimate, the command filters, a baseline's integrators and reference models; only the
  entries the variant moves or reads).  ``output`` gives the command ``tau_cmd`` (Eq. 35's tau, before
  the limits), ``rates`` the states' rates, and ``rk4`` one step of the controller alone with ``y`` held:
  the states' RK4 step and the command within the limits at the step's start (what the loop's
  zero-order hold samples); ``command`` that command alone.
* the **plant** reads the force demanded of it (``u``), the exogenous entries it needs (the disturbance
  and the current) and its parameters; ``rates`` and ``rk4`` (``u`` held over the step).

Both sides are built by the closed loop's own builders (``closed_loop.build_law``, ``paper_plant``,
``remus100_vehicle``) on symbols where the loop has expressions, so every operation is the loop's: a
harness that combines the two sides' stage values in the loop's RK4 formula gives the generated step's
bits (tests/test_export.py), and where the controller sees a held measurement and its command is held
(sampled control with sensors) the controller's ``rk4`` alone is the loop's step of its states.

The navigation filter between the sensors and the controller is the loop's own kernel
(:func:`build_navigation_side`). On the REMUS 100 with fins the allocation goes with the controller: the loop's
reads the true relative velocity, the exported one that of the state the controller sees in the current it is
told (:func:`_fin_allocation`), the same where the controller sees the true state and the true current.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from . import closed_loop, layout, navigation
from .controller import LawOptions

#: The state groups of the controller (the rest, the plant's and its actuators', belong to the plant).
CONTROLLER_GROUPS = ("regulator", "estimate", "filter", "baseline")
#: The exogenous groups the plant may read (the jet is the controller's, the sensor errors the sensors').
PLANT_EXO_GROUPS = ("disturbance", "current", "current_rate", "current_acceleration")


@dataclass
class Side:
    """One side of the cut loop: its functions and the positions of its vectors in the loop's.

    Attributes
    ----------
    functions : dict of casadi.Function
        ``output``, ``rates``, ``rk4`` (controller) or ``rates``, ``rk4`` (plant).
    state, parameters, inputs : tuple of int
        Positions in the family's state, parameter and (plant) exogenous vectors.
    fins : bool
        The command is the REMUS 100's fin and propeller commands (else the forces X, M, N).
    """

    functions: dict
    state: tuple
    parameters: tuple
    inputs: tuple = ()
    fins: bool = False


def _subvector(symbol, positions):
    return ca.vertcat(*(symbol[i] for i in positions)) if positions else ca.SX(0, 1)


def _read(expressions, symbol):
    """Positions of ``symbol``'s entries that ``expressions`` depend on structurally."""
    return sorted(set(ca.jacobian_sparsity(expressions, symbol).get_col()))


def _moving_or_read(rates, read, positions):
    """The entries of ``positions`` whose rate is not structurally zero or that are read."""
    return tuple(j for k, j in enumerate(positions) if not rates[k].is_zero() or j in read)


def _rk4(rates, x0, stage_inputs, h):
    """The loop's classical RK4 formula (``closed_loop.build_functions``), the same operations in the same
    order: ``stage_inputs`` are the extra arguments at t, t + h/2, t + h."""
    first, half, last = stage_inputs
    k1 = rates(x0, *first)
    k2 = rates(x0 + h / 2 * k1, *half)
    k3 = rates(x0 + h / 2 * k2, *half)
    k4 = rates(x0 + h * k3, *last)
    return x0 + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _fin_allocation(q, y, water, params, tau_max):
    """The REMUS 100's allocation of a law on the fins, as the loop's (``closed_loop.remus100_closed_loop``) but at
    the relative velocity of the plant state the controller sees ``y`` in the water current it assumes
    ``water`` (earth frame; the loop's reads the true state and the current): the commands ``(n, delta_s,
    delta_r)`` within their magnitude limits; a baseline's anti-windup sees their saturation, as in the loop."""
    plant = {n: params[f"plant_{n}"] for n in layout.REMUS100_PARAMS}
    nu_r = closed_loop.remus100.relative_velocity(y, water)
    magnitude = ca.vertcat(params["n_max"], params["delta_s_max"], params["delta_r_max"])
    if "fin_commands" in q:  # a law that commands the actuators itself (docs/baselines.md §2.5)
        allocation, command = closed_loop._fin_commands(q, params, nu_r, plant, magnitude)
    else:
        limited = closed_loop._clip(q["tau"], tau_max)
        allocation = ca.vertcat(*closed_loop.remus100.allocation(limited[0], limited[1], limited[2], nu_r, plant))
        command = closed_loop._clip(allocation, magnitude)
    saturated = [ca.fabs(allocation[j]) > magnitude[j] for j in range(3)]
    if "integrator_errors" in q:
        q["baseline_dot"] = ca.vertcat(closed_loop.baseline.integrator_rates(q, tau_max, saturated),
                                       q["baseline_dot"][3:])
    return command


def build_controller_side(options, prefix):
    """The controller of variant ``options`` alone: ``{prefix}_output_kernel``, ``{prefix}_rates_kernel``,
    ``{prefix}_rk4_kernel`` and ``{prefix}_command_kernel``, each with the inputs ``xc, y, jet(s), water, p``.

    Its command is the law's force (X, M, N) (``fins``: False), or on the REMUS 100 with ``inputs="fins"`` the
    fin and propeller commands of :func:`_fin_allocation` (``fins``: True; ``water`` is read there only)."""
    vectors = layout.FAMILY_LAYOUTS[options.plant]
    X, P, JET = vectors["state"], vectors["param"], vectors["jet"]
    x = ca.SX.sym("x", len(X))
    p = ca.SX.sym("p", len(P))
    jet = ca.SX.sym("jet", len(JET))
    water = ca.SX.sym("water", 3)
    plant_names = X.group_names("plant")
    y = ca.SX.sym("y", len(plant_names))
    params = {n: p[i] for i, n in enumerate(P.names)}
    vehicle_model = {n: params[f"model_{n}"] for n in layout.VEHICLE_PARAMS}
    tau_max = ca.vertcat(*(params[n] for n in layout.LIMIT_PARAMS))
    state = dict({n: x[i] for i, n in enumerate(X.names)}, **{n: y[i] for i, n in enumerate(plant_names)})
    q = closed_loop.build_law(state, jet, vehicle_model, params, tau_max, options)
    closed_loop._scalars(q)
    fins = options.plant == "remus100" and options.inputs == "fins"
    command_expr = _fin_allocation(q, y, water, params, tau_max) if fins else q["tau"]
    positions = [j for g in CONTROLLER_GROUPS for j in range(*X.groups[g])]
    all_rates = ca.vertcat(q["S_dot"], q["what_dot"], q["filter_dot"], q["baseline_dot"])
    both = ca.vertcat(command_expr, all_rates)
    read = set(_read(both, x))
    if read - set(positions):
        raise ValueError(f"the law of {options} reads plant states outside what it sees: "
                         f"{[X.names[j] for j in sorted(read - set(positions))]}")
    kept = _moving_or_read([all_rates[k] for k in range(all_rates.numel())], read, positions)
    # the parameters it reads, and the limits of Assumption 1 (the held command is within them)
    pc = tuple(sorted(set(_read(both, p)) | {P.index(n) for n in layout.LIMIT_PARAMS}))
    xc, pcs = _subvector(x, kept), _subvector(p, pc)
    rates_c = ca.vertcat(*(all_rates[positions.index(j)] for j in kept)) if kept else ca.SX(0, 1)
    opts = {"cse": True}
    names = ["xc", "y", "jet", "water", "p"]
    output = ca.Function(f"{prefix}_output_kernel", [xc, y, jet, water, pcs], [ca.densify(command_expr)], names,
                         ["command"], opts)
    rates = ca.Function(f"{prefix}_rates_kernel", [xc, y, jet, water, pcs], [ca.densify(rates_c)], names,
                        ["xc_dot"], opts)
    xc0, y0, pc0 = ca.SX.sym("xc", xc.numel()), ca.SX.sym("y", y.numel()), ca.SX.sym("p", pcs.numel())
    water0 = ca.SX.sym("water", 3)
    jets = [ca.SX.sym(n, jet.numel()) for n in ("jet0", "jet_half", "jet1")]
    h = ca.SX.sym("h")
    first = output(xc0, y0, jets[0], water0, pc0)
    if fins:  # the fin commands are within their own limits already
        held = first
    else:
        limits = ca.vertcat(*(pc0[pc.index(P.index(n))] for n in layout.LIMIT_PARAMS))
        held = ca.fmin(ca.fmax(first, -limits), limits)
    xc_next = _rk4(lambda xs, j: rates(xs, y0, j, water0, pc0), xc0, [(jets[0],), (jets[1],), (jets[2],)], h)
    rk4 = ca.Function(f"{prefix}_rk4_kernel", [xc0, y0, *jets, water0, pc0, h], [xc_next, held],
                      ["xc", "y", "jet0", "jet_half", "jet1", "water", "p", "h"], ["xc_next", "tau"], opts)
    command = ca.Function(f"{prefix}_command_kernel", [xc0, y0, jets[0], water0, pc0], [held], names, ["tau"], opts)
    return Side({"output": output, "rates": rates, "rk4": rk4, "command": command}, kept, pc, fins=fins)


def build_plant_side(options, prefix):
    """The plant of variant ``options`` alone: ``{prefix}_rates_kernel`` and ``{prefix}_rk4_kernel`` (the demand
    ``u`` held over the step)."""
    vectors = layout.FAMILY_LAYOUTS[options.plant]
    X, P, EXO = vectors["state"], vectors["param"], vectors["exo"]
    x, p, exo = ca.SX.sym("x", len(X)), ca.SX.sym("p", len(P)), ca.SX.sym("exo", len(EXO))
    u = ca.SX.sym("u", 3)
    params = {n: p[i] for i, n in enumerate(P.names)}
    tau_max = ca.vertcat(*(params[n] for n in layout.LIMIT_PARAMS))
    if options.plant == "remus100":
        drive = u if options.inputs == "fins" else closed_loop._clip(u, tau_max)  # fin commands, or forces
        nu_r = closed_loop.remus100.relative_velocity(x[X.slice("plant")], exo[EXO.slice("current")])
        act_dot, _, plant_dot = closed_loop.remus100_vehicle(x, exo, params, options.inputs, drive, nu_r)
        parts = {"pose": plant_dot[0:6], "velocity": plant_dot[6:12], "actuator": act_dot}
    else:
        v = closed_loop.paper_plant(x, u, exo, params, tau_max, options.environment == "ocean")
        parts = {"pose": v["pose_dot"], "velocity": v["velocity_dot"], "actuator": v["actuator_dot"]}
    positions = [j for g in ("pose", "velocity", "actuator") for j in range(*X.groups[g])]
    rates_expr = ca.vertcat(parts["pose"], parts["velocity"], parts["actuator"])  # in the order of positions
    all_rates = [rates_expr[k] for k in range(rates_expr.numel())]
    read = set(_read(rates_expr, x))
    if read - set(positions):
        raise ValueError(f"the plant of {options} reads controller states {sorted(read - set(positions))}")
    kept = _moving_or_read(all_rates, read, positions)
    exo_positions = [j for g in PLANT_EXO_GROUPS for j in range(*EXO.groups[g])]
    exo_read = set(_read(rates_expr, exo))
    if exo_read - set(exo_positions):
        raise ValueError(f"the plant of {options} reads exogenous entries beyond {PLANT_EXO_GROUPS}")
    w_positions = tuple(sorted(exo_read))  # the environment it reads: no current in still water
    pp = tuple(_read(rates_expr, p))
    xp, w, pps = _subvector(x, kept), _subvector(exo, w_positions), _subvector(p, pp)
    rates_p = ca.vertcat(*(all_rates[positions.index(j)] for j in kept))
    opts = {"cse": True}
    rates = ca.Function(f"{prefix}_rates_kernel", [xp, u, w, pps], [ca.densify(rates_p)],
                        ["xp", "u", "w", "p"], ["xp_dot"], opts)
    xp0, u0, pp0 = ca.SX.sym("xp", xp.numel()), ca.SX.sym("u", 3), ca.SX.sym("p", pps.numel())
    ws = [ca.SX.sym(n, w.numel()) for n in ("w0", "w_half", "w1")]
    h = ca.SX.sym("h")
    xp_next = _rk4(lambda xs, wk: rates(xs, u0, wk, pp0), xp0, [(ws[0],), (ws[1],), (ws[2],)], h)
    rk4 = ca.Function(f"{prefix}_rk4_kernel", [xp0, u0, *ws, pp0, h], [xp_next],
                      ["xp", "u", "w0", "w_half", "w1", "p", "h"], ["xp_next"], opts)
    return Side({"rates": rates, "rk4": rk4}, kept, pp, w_positions)


def build_navigation_side(family, prefix):
    """The navigation filter of the loop of ``family`` (``navigation.build_loop_filter``: predict, fuse what
    is fresh, give the estimate the controller reads), named ``{prefix}_navigation_{family}``: the kernel the
    exported controller runs at its filter instants, the loop's own."""
    return navigation.build_loop_filter(family, prefix=prefix)


def build(variant, prefix="auvsim"):
    """The two sides of a generated variant (``layout.GENERATED_VARIANTS``): ``(controller, plant)``, their
    functions named ``{prefix}_controller_*`` and ``{prefix}_plant_*``."""
    options = LawOptions(**layout.GENERATED_VARIANTS[variant])
    return build_controller_side(options, f"{prefix}_controller"), build_plant_side(options, f"{prefix}_plant")

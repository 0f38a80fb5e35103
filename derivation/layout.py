"""Names, order and named slices of every vector that crosses the generated-code boundary.

This module is the single source of the layouts written to
``generated/manifest.json``: the closed-loop state, the exogenous signal
(reference jet and disturbances) sampled at every Runge-Kutta stage, the
run-time parameters, the hold input (zero-order hold of the control) and the
recorded outputs.  Each vector is a :class:`VectorLayout`: its names, and
named groups of consecutive entries (``STATE.slice("plant")``).  No code
outside this module indexes a vector by a literal position: it asks the
layout (``STATE.index("theta")``), so that adding an entry shifts nothing
silently.  The runtime (``auvsim``) builds the same objects from the
manifest, never from this module's tuples, so an installed package and its
generated code cannot disagree.

Each variant family (``LawOptions.plant``) has its own layouts
(:data:`FAMILY_LAYOUTS`): the paper's 5-DOF vehicle (the module-level
``STATE``, ``PARAM``, ``OUTPUT``, ... as before there were families) and the
REMUS 100 six-DOF plant (``REMUS100_STATE``, ...: roll and its rate, the
six-DOF parameters, the actuator states, the allocation and the produced
forces; the same exogenous signal and control vectors).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

PROJECT_PREFIX = "auvsim"


@dataclass(frozen=True)
class VectorLayout:
    """The names of a vector's entries and named groups of consecutive entries.

    Parameters
    ----------
    names : tuple of str
        Entry names in order.
    groups : dict
        Group name -> ``(start, stop)``, half-open, in entry positions.

    Examples
    --------
    >>> v = VectorLayout.from_groups(("pos", ("x", "y")), ("speed", ("u",)))
    >>> v.index("u"), v.slice("pos")
    (2, slice(0, 2, None))
    """

    names: tuple
    groups: dict

    @classmethod
    def from_groups(cls, *groups, spans=None):
        """Concatenate ``(group, names)`` pairs; ``spans`` names runs of consecutive groups.

        ``spans`` maps a name to ``(first_group, last_group)``: the union of the
        groups from the first to the last, which must be consecutive.
        """
        names, bounds, start = [], {}, 0
        for group, entries in groups:
            names += list(entries)
            bounds[group] = (start, start + len(entries))
            start += len(entries)
        for span, (first, last) in (spans or {}).items():
            bounds[span] = (bounds[first][0], bounds[last][1])
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate names in a layout: {names}")
        return cls(tuple(names), bounds)

    @classmethod
    def from_manifest(cls, entry):
        """Rebuild a layout from its manifest entry (:meth:`as_manifest`)."""
        return cls(tuple(entry["names"]), {k: tuple(v) for k, v in entry["groups"].items()})

    def as_manifest(self):
        return {"names": list(self.names), "groups": {k: list(v) for k, v in self.groups.items()}}

    def __len__(self):
        return len(self.names)

    def index(self, name):
        """Position of the entry ``name``."""
        try:
            return self._positions[name]
        except KeyError:
            raise KeyError(f"no entry {name!r}; entries: {', '.join(self.names)}") from None

    def indices(self, names):
        """Positions of several entries, as a list."""
        return [self.index(n) for n in names]

    def slice(self, group):
        """The ``slice`` of the named group."""
        try:
            start, stop = self.groups[group]
        except KeyError:
            raise KeyError(f"no group {group!r}; groups: {', '.join(self.groups)}") from None
        return slice(start, stop)

    def tile(self, parts, size=len):
        """The values of ``parts`` (group -> value) in vector order, checked to tile the vector.

        Each value must have the group's length (``size(value)``) and the groups
        must cover every entry once, so that a concatenation of the result is
        the whole vector in its order.
        """
        ordered = sorted(parts, key=lambda g: self.groups[g][0])
        position = 0
        for group in ordered:
            start, stop = self.groups[group]
            if start != position or size(parts[group]) != stop - start:
                raise ValueError(f"group {group!r} does not tile the layout at entry {position}")
            position = stop
        if position != len(self.names):
            raise ValueError(f"groups {ordered} cover {position} of {len(self.names)} entries")
        return [parts[g] for g in ordered]

    def group_names(self, group):
        """The entry names of a group."""
        return self.names[self.slice(group)]

    @cached_property
    def _positions(self):
        return {n: i for i, n in enumerate(self.names)}


# --- the closed-loop state --------------------------------------------------
#: Plant states: position (NED), attitude (pitch, yaw), body velocities (Eq. 3-4).
POSITION = ("x", "y", "z")
ATTITUDE = ("theta", "psi")
VELOCITY = ("u", "v", "w", "q", "r")
PLANT_STATES = POSITION + ATTITUDE + VELOCITY
#: Regulator outputs of the shunting model (Eq. 28), one per regulated error.
REGULATOR_STATES = ("S_u", "S_q", "S_r")
#: Disturbance estimates what_i (docs/law.md §4).
ESTIMATE_STATES = ("what_u", "what_q", "what_r")
#: Second-order command filters on q_d and r_d (output and its derivative).
#: Integrated in every variant; they feed the law only where
#: ``derivatives="filtered"`` (docs/default_scenario.md, D1).
FILTER_STATES = ("xf_q", "xf_q_dot", "xf_r", "xf_r_dot")
#: Outputs of the first-order actuators (lag and rate limit), when they are on (docs/environment.md §4).
ACTUATOR_STATES = ("tau_act_u", "tau_act_q", "tau_act_r")
#: States of the baseline controller families (docs/baselines.md §2-3): the autopilots' integrators
#: (surge, pitch, heading), the integral-LOS states (cross-track, vertical-track), the adaptive-LOS
#: estimates of the crab angles (horizontal, vertical), and the third-order reference models of the
#: heading and the pitch (angle, rate, acceleration).  Integrated in every variant; in the paper's law
#: and in a family that does not use one, they stay where they start.
BASELINE_STATES = ("int_u", "int_theta", "int_psi", "ilos_y", "ilos_z", "crab_h", "crab_v",
                   "psi_ref", "psi_ref_rate", "psi_ref_acc", "theta_ref", "theta_ref_rate", "theta_ref_acc",
                   # PythonVehicleSimulator's depth autopilot (pvs_autopilots): the low-passed depth command, its integral
                   "depth_cmd_filtered", "int_depth")
STATE = VectorLayout.from_groups(
    ("position", POSITION), ("attitude", ATTITUDE), ("velocity", VELOCITY),
    ("regulator", REGULATOR_STATES), ("estimate", ESTIMATE_STATES), ("filter", FILTER_STATES),
    ("actuator", ACTUATOR_STATES), ("baseline", BASELINE_STATES),
    spans={"plant": ("position", "velocity"), "pose": ("position", "attitude")},
)
STATE_NAMES = STATE.names

# --- the exogenous signal, sampled at every RK stage --------------------------
#: Reference jet p_d, p_d', p_d'', p_d''' (docs/reference.md §2): ``x_d1`` is x_d'.
JET_LEVELS = tuple(tuple(f"{axis}_d{'' if k == 0 else k}" for axis in ("x", "y", "z")) for k in range(4))
JET_NAMES = sum(JET_LEVELS, ())
#: True disturbance forces/moments on (u, v, w, q, r) at each stage: constant, sinusoidal,
#: Gauss-Markov and wave loads summed (docs/model.md §5, docs/environment.md §2).
DISTURBANCE_NAMES = ("omega_u", "omega_v", "omega_w", "omega_q", "omega_r")
#: Current velocity in the earth frame (north, east, down) and its time derivative (docs/environment.md §1).
CURRENT_NAMES = ("current_n", "current_e", "current_d")
CURRENT_RATE_NAMES = ("current_n_dot", "current_e_dot", "current_d_dot")
#: The water's own (material) acceleration at the vehicle, earth frame: the pressure gradient that
#: accelerates the water pushes the hull with rho V times it (the Froude-Krylov force, docs/environment.md
#: §1).  Equal to the rate for a current uniform in space; zero for a steady depth profile, whose rate
#: along the vehicle's path is not an acceleration of the water.
CURRENT_ACCELERATION_NAMES = ("current_n_acc", "current_e_acc", "current_d_acc")
#: Measurement error of every plant state at each step (white noise plus bias), added when a sensor
#: samples (docs/environment.md §3).
NOISE_NAMES = tuple(f"noise_{n}" for n in PLANT_STATES)
JET = VectorLayout.from_groups(
    *((f"p_d{k}", level) for k, level in enumerate(JET_LEVELS)),
    spans={"differentiable": ("p_d0", "p_d2"), "rates": ("p_d1", "p_d3")},
)
EXO = VectorLayout.from_groups(("jet", JET.names), ("disturbance", DISTURBANCE_NAMES), ("current", CURRENT_NAMES),
                               ("current_rate", CURRENT_RATE_NAMES),
                               ("current_acceleration", CURRENT_ACCELERATION_NAMES), ("noise", NOISE_NAMES))
EXO_NAMES = EXO.names

# --- run-time parameters -------------------------------------------------------
#: Vehicle parameters of Eq. (4); d_ii = linear + quadratic * |velocity| (docs/model.md §4).
VEHICLE_PARAMS = (
    "m11", "m22", "m33", "m55", "m66",
    "X_u", "X_uu", "Y_v", "Y_vv", "Z_w", "Z_ww",
    "M_q", "M_qq", "N_r", "N_rr",
    "W_GM",  # rho g Nabla GM_L, N m
    "m",     # rigid-body mass = rho V (neutrally buoyant): the current's terms m (a_w - a_c) (docs/environment.md §1)
)
#: Controller gains and regulator constants (Eq. 17, 23, 28; docs/law.md §8).
CONTROLLER_PARAMS = (
    "k1", "k2", "k3", "k4", "k5",
    "c_u", "c_q", "c_r",
    "A_u", "A_q", "A_r",
    "B_u", "B_q", "B_r",
    "D_u", "D_q", "D_r",
    "sigma_u", "sigma_q", "sigma_r",
    # command filter x'' = w^2 (q_d - x) - 2 zeta w x' (filtered variants)
    "filter_omega", "filter_zeta",
    # projection of the estimates onto |what_i| <= what_max_i (inf = off)
    "what_max_u", "what_max_q", "what_max_r",
    # smooth limit |sin e_psi|, |sin e_theta| <= virtual_velocity_max of alpha_d, beta_d (inf = off)
    "virtual_velocity_max",
)
#: Input limits of Assumption 1 (inf = no limit).
LIMIT_PARAMS = ("tau_max_u", "tau_max_q", "tau_max_r")
#: First-order actuators: on (> 0.5) or off, time constants and rate limits per channel.
ACTUATOR_PARAMS = ("actuator_on", "actuator_T_u", "actuator_T_q", "actuator_T_r",
                   "actuator_rate_u", "actuator_rate_q", "actuator_rate_r")
#: Gains of the baseline families (docs/baselines.md §2-3): lookahead distances, ILOS and ALOS
#: gains, the along-track speed law, the PI surge and PID pitch and heading autopilots (acceleration
#: gains: the moment is the model's inertia times them), the integral sliding-mode autopilots and the
#: third-order reference models.
BASELINE_PARAMS = (
    "los_delta_h", "los_delta_v", "ilos_kappa_h", "ilos_kappa_v", "alos_gamma_h", "alos_gamma_v",
    "speed_k", "speed_delta",
    "pid_kp_u", "pid_ki_u", "pid_kp_theta", "pid_kd_theta", "pid_ki_theta", "pid_kp_psi", "pid_kd_psi", "pid_ki_psi",
    "smc_lambda_theta", "smc_lambda_psi", "smc_kd_theta", "smc_kd_psi", "smc_k_theta", "smc_k_psi",
    "smc_phi_theta", "smc_phi_psi",
    "ref_omega_theta", "ref_omega_psi", "ref_zeta_theta", "ref_zeta_psi",
    # PythonVehicleSimulator's REMUS 100 autopilots on the fins (family pvs_autopilots, docs/baselines.md §2.5;
    # their defaults, PVS's, are cited in auvsim/scenario/controller.py)
    "pvs_omega_z", "pvs_kp_z", "pvs_t_z", "pvs_kp_theta", "pvs_kd_theta", "pvs_ki_theta", "pvs_k_w",
    "pvs_nomoto_t", "pvs_nomoto_k", "pvs_lambda", "pvs_kd", "pvs_k_sigma", "pvs_phi",
    "pvs_ref_omega", "pvs_ref_zeta", "pvs_r_max", "pvs_rpm",
)

#: The gains each baseline family reads (``derivation.baseline``, docs/baselines.md): tests/test_baselines.py
#: holds the CasADi loop and the manifest's ``params_read`` (what ``auvsim tune`` may tune) to it.
_LOS_PID = ("los_delta_h", "los_delta_v", "speed_k", "speed_delta", "pid_kp_u", "pid_ki_u", "pid_kp_theta",
            "pid_kd_theta", "pid_ki_theta", "pid_kp_psi", "pid_kd_psi", "pid_ki_psi")
BASELINE_GAINS_USED = {
    "los_pid": _LOS_PID,
    "ilos_pid": _LOS_PID + ("ilos_kappa_h", "ilos_kappa_v"),
    "alos_smc": ("los_delta_h", "los_delta_v", "alos_gamma_h", "alos_gamma_v", "speed_k", "speed_delta", "pid_kp_u",
                 "pid_ki_u") + tuple(n for n in BASELINE_PARAMS if n.startswith(("smc_", "ref_"))),
    "pvs_autopilots": ("los_delta_h", "speed_k", "speed_delta", "pid_kp_u", "pid_ki_u")
    + tuple(n for n in BASELINE_PARAMS if n.startswith("pvs_")),
}

#: The plant and the controller's internal model have separate vehicle
#: parameters so that model mismatch needs no regeneration.
PARAM = VectorLayout.from_groups(
    ("plant", tuple(f"plant_{n}" for n in VEHICLE_PARAMS)),
    ("model", tuple(f"model_{n}" for n in VEHICLE_PARAMS)),
    ("controller", CONTROLLER_PARAMS),
    ("limits", LIMIT_PARAMS),
    ("actuators", ACTUATOR_PARAMS),
    ("baseline", BASELINE_PARAMS),
)
PARAM_NAMES = PARAM.names

# --- zero-order hold, step auxiliaries, control and recorded outputs --------------
#: Zero-order holds, written by the C loop at sampling instants: the control (flag > 0.5 means
#: hold, and the held demand), and the measured plant state the controller sees (flag > 0.5: the
#: controller uses the measurement instead of the true state).
MEASURED = tuple(f"meas_{n}" for n in PLANT_STATES)
HOLD = VectorLayout.from_groups(("flag", ("hold",)), ("tau", ("tau_hold_u", "tau_hold_q", "tau_hold_r")),
                                ("measurement_flag", ("measuring",)), ("measured", MEASURED))
HOLD_NAMES = HOLD.names

#: The position error p - p_d in the path frame of the reference (x along p_d', z in the vertical
#: plane of p_d', the frame R(theta_d, psi_d)): along-track, cross-track (positive to starboard of the
#: path) and vertical-track (positive below it) errors, the errors of LOS guidance (docs/baselines.md
#: §1), recorded for every family.
TRACK_ERROR_NAMES = ("e_along", "e_cross", "e_vertical")
#: Auxiliary output of one RK4 step, evaluated at the step's start (stage 1): what the loop
#: checks (det(I - G)), and the channels of the online metrics (the "monitor" of
#: ``auvsim/core/_core.c``): inputs, errors, regulated outputs, pitch and the limit flags.
STEP_AUX = VectorLayout.from_groups(
    ("decoupling_det", ("decoupling_det",)),
    ("tau_applied", ("tau_u", "tau_q", "tau_r")),
    ("tau_cmd", ("tau_u_cmd", "tau_q_cmd", "tau_r_cmd")),
    ("tracking", ("E",)),
    ("velocity_errors", ("e_u", "e_q", "e_r")),
    ("regulated", ("regulated_u", "regulated_q", "regulated_r")),
    ("attitude", ("theta",)),
    ("beyond_limit", ("beyond_u", "beyond_q", "beyond_r")),  # 1 where |tau_cmd| exceeds tau_max
    ("current_speed", ("current_speed",)),
    ("measurement_error", tuple(f"meas_err_{n}" for n in PLANT_STATES)),  # what the controller sees - truth
    ("track_errors", TRACK_ERROR_NAMES),
)
STEP_AUX_NAMES = STEP_AUX.names

#: Outputs of the ``control`` function (used for zero-order-hold sampling).
CONTROL = VectorLayout.from_groups(
    ("tau_cmd", ("tau_u_cmd", "tau_q_cmd", "tau_r_cmd")),
    ("tau_hold", ("tau_u_hold", "tau_q_hold", "tau_r_hold")),  # the command within its limits: what is held
    ("decoupling_det", ("decoupling_det",)),
)
CONTROL_NAMES = CONTROL.names

#: Recorded outputs, evaluated at one time and state.
OUTPUT = VectorLayout.from_groups(
    ("tau_cmd", ("tau_u_cmd", "tau_q_cmd", "tau_r_cmd")),      # control law before limits
    ("tau_applied", ("tau_u", "tau_q", "tau_r")),              # applied to the plant
    ("pose_errors", ("e_x", "e_y", "e_z", "e_theta", "e_psi")),
    ("velocity_errors", ("e_u", "e_q", "e_r", "e_alpha", "e_beta")),
    ("virtual_controls", ("u_d", "q_d", "r_d", "alpha_d", "beta_d")),
    ("virtual_control_rates", ("u_d_dot", "q_d_dot", "r_d_dot", "alpha_d_dot", "beta_d_dot")),
    ("rates_used", ("q_d_dot_used", "r_d_dot_used")),
    ("decoupling", ("decoupling_det", "G_qu", "G_qq", "G_qr", "G_ru", "G_rq", "G_rr")),
    ("lyapunov", ("V5", "E")),
    ("reference_attitude", ("theta_d", "psi_d", "v_t", "v_p")),
    ("tau_demand", ("tau_u_demand", "tau_q_demand", "tau_r_demand")),  # to the actuators (after the hold)
    ("disturbance", DISTURBANCE_NAMES),
    ("current", CURRENT_NAMES),
    ("current_body", ("current_u", "current_v", "current_w")),
    ("relative_velocity", ("u_r", "v_r", "w_r")),
    ("measured", MEASURED),  # the plant state the controller sees
    ("track_errors", TRACK_ERROR_NAMES),
    # the attitude the law steers to: a baseline's guidance commands (before its reference model),
    # the reference's theta_d, psi_d for the paper's law
    ("attitude_commands", ("theta_cmd", "psi_cmd")),
)
OUTPUT_NAMES = OUTPUT.names

# --- the loop's settings: what the compiled loop reads of a run beyond its vectors -----------------
#: The settings of one run that the C loops (auvsim/core/_core.c, auvsim/tune/_sensitivity.c) read, as one
#: float64 vector: the step; the event checks (the positions of theta and det(I - G), the pitch limit,
#: the model's domain |theta| < pi/2, the det(I - G) threshold and whether a sign change ends the run);
#: the zero-order hold (every how many steps, where its flag and command sit, where the command sits in
#: the control's output); the sensors (how many channels, where the measurements, the true states and
#: the noise sit) and the sample period in steps of every plant state (0: not measured).  Positions are
#: entries of the vectors (whole numbers stored exactly as doubles).  Every entry before the periods has
#: the same position in every family: ``generated/auvsim_loop.h`` names them for C (``AUVSIM_LOOP_*``).
LOOP_STEP = ("h",)
LOOP_EVENTS = ("theta_index", "theta_limit", "theta_domain", "det_index", "det_threshold", "det_sign_change")
LOOP_HOLD = ("hold_every", "hold_flag_index", "hold_tau_start", "control_tau_hold_start", "n_tau")
LOOP_SENSORS = ("n_sensors", "sensor_hold_start", "sensor_state_start", "sensor_noise_start")
#: The navigation filter (docs/navigation.md §5; every entry 0 with it off): which family's filter kernel
#: (``NAVIGATION_FAMILIES`` position + 1), every how many steps it runs, where the raw samples and the
#: recorded part sit in its vector (``NAVIGATION_LAYOUTS[family]["filter"]``), which step-auxiliary channel is
#: the applied surge force and where the filter's vector sums it (and counts the steps) between instants.
LOOP_NAVIGATION = ("navigation_filter", "navigation_every", "navigation_raw_start", "navigation_record_start",
                   "navigation_record_size", "navigation_force_index", "navigation_force_start")


def loop_layout(plant_states):
    """The loop settings of a family whose plant states are ``plant_states`` (one sample period each)."""
    return VectorLayout.from_groups(("step", LOOP_STEP), ("events", LOOP_EVENTS), ("hold", LOOP_HOLD),
                                    ("sensors", LOOP_SENSORS), ("navigation", LOOP_NAVIGATION),
                                    ("sensor_period", tuple(f"period_{n}" for n in plant_states)))


LOOP = loop_layout(PLANT_STATES)

#: Every layout by the name the manifest gives it.
LAYOUTS = {"state": STATE, "jet": JET, "exo": EXO, "param": PARAM, "hold": HOLD, "step_aux": STEP_AUX,
           "control": CONTROL, "output": OUTPUT, "loop": LOOP}

# --- the REMUS 100 family (docs/remus100.md, docs/remus100_study.md) -----------------------------
#: The REMUS 100 plant state (docs/remus100.md §1): NED position, zyx Euler angles (roll phi too),
#: body velocity over the ground and body angular rate.
REMUS100_PLANT_STATES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
#: Generalised force and moment components in body axes about the CO.
REMUS100_FORCE_NAMES = ("X", "Y", "Z", "K", "M", "N")
#: The actuator commands: shaft speed (rpm), stern planes and rudder (rad), in the order the
#: allocation returns them (``derivation.remus100.allocation``).
REMUS100_ACTUATOR_NAMES = ("n", "delta_s", "delta_r")
#: The run-time parameters of the six-DOF plant, in the order of its parameter vector. Values,
#: units and sources: ``derivation.remus100_parameters.PARAMETERS`` (docs/remus100.md §4).
REMUS100_PARAMS = (
    # environment
    "rho", "g",
    # rigid body: mass, principal inertia about the CG, CG and CB w.r.t. the CO, buoyancy
    "m", "I_x", "I_y", "I_z", "x_g", "y_g", "z_g", "x_b", "y_b", "z_b", "buoyancy",
    # added mass (SNAME derivatives, negative) and the factor on the Munk couplings of C_A
    "X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot", "munk_factor",
    # linear damping (diagonal of D, positive) and the decay of its surge entry with speed
    "D11", "D22", "D33", "D44", "D55", "D66", "D11_decay",
    # hull lift and drag (forceLiftDrag.m)
    "S_hull", "CD_0", "CL_alpha", "CD_induced",
    # cross-flow drag (crossFlowDrag.m)
    "L_hull", "D_hull", "Cd_crossflow",
    # propeller
    "D_prop", "t_prop", "wake_factor", "KT_0", "KT_max", "KQ_0", "KQ_max", "J_max", "K_prop_scale",
    # rudder and stern planes
    "A_rudder", "CL_rudder", "x_rudder", "A_stern", "CL_stern", "x_stern",
    # allocation: the speed floor of the fin inversion
    "U_alloc_min",
)
#: Magnitude limits, rate limits and time constants of the three actuators, in rpm, rad and s
#: (values and sources: ``derivation.remus100_parameters.ACTUATORS``, there in degrees).
REMUS100_ACTUATOR_PARAMS = (
    "n_max", "delta_r_max", "delta_s_max",
    "n_rate_max", "delta_r_rate_max", "delta_s_rate_max",
    "T_n", "T_delta_r", "T_delta_s",
)
#: The actuators' outputs as states (lag and rate limit), integrated in every REMUS variant; they
#: drive the plant where ``inputs="fins"`` and stay where they start where ``inputs="forces"``.
REMUS100_ACTUATOR_STATES = ("n_act", "delta_s_act", "delta_r_act")
REMUS100_STATE = VectorLayout.from_groups(
    ("position", POSITION), ("attitude", REMUS100_PLANT_STATES[3:6]), ("velocity", REMUS100_PLANT_STATES[6:12]),
    ("regulator", REGULATOR_STATES), ("estimate", ESTIMATE_STATES), ("filter", FILTER_STATES),
    ("actuator", REMUS100_ACTUATOR_STATES), ("baseline", BASELINE_STATES),
    spans={"plant": ("position", "velocity"), "pose": ("position", "attitude")},
)
#: The plant's six-DOF parameters, the controller's 5-DOF model (the paper's, derived from the
#: six-DOF model: docs/remus100.md §6), the gains, the limits of Assumption 1 and the actuators.
REMUS100_PARAM = VectorLayout.from_groups(
    ("plant", tuple(f"plant_{n}" for n in REMUS100_PARAMS)),
    ("model", tuple(f"model_{n}" for n in VEHICLE_PARAMS)),
    ("controller", CONTROLLER_PARAMS),
    ("limits", LIMIT_PARAMS),
    ("actuators", REMUS100_ACTUATOR_PARAMS),
    ("baseline", BASELINE_PARAMS),
)
#: The sensors' error of every plant state, roll and its rate too (docs/environment.md §3: the AHRS's roll
#: and the gyro's roll rate are sampled with its pitch's and pitch rate's noise, docs/navigation.md §5.7).
REMUS100_NOISE_NAMES = tuple(f"noise_{n}" for n in REMUS100_PLANT_STATES)
REMUS100_EXO = VectorLayout.from_groups(*((g, EXO.group_names(g)) for g in EXO.groups if g != "noise"),
                                        ("noise", REMUS100_NOISE_NAMES))
REMUS100_MEASURED = tuple(f"meas_{n}" for n in REMUS100_PLANT_STATES)
#: The zero-order hold of the demanded generalised forces, and the measured plant state the controller sees
#: (flag > 0.5: the law reads the measurement instead of the true state), as in the paper's loop.
REMUS100_HOLD = VectorLayout.from_groups(("flag", ("hold",)), ("tau", ("tau_hold_u", "tau_hold_q", "tau_hold_r")),
                                         ("measurement_flag", ("measuring",)), ("measured", REMUS100_MEASURED))
#: What the allocation asks of each actuator (unlimited), what it is driven to (within the magnitude
#: limits), and the generalised forces the actuators produce on the plant.
ALLOCATION_NAMES = tuple(f"{a}_alloc" for a in REMUS100_ACTUATOR_NAMES)
ACTUATOR_COMMAND_NAMES = tuple(f"{a}_cmd" for a in REMUS100_ACTUATOR_NAMES)
PRODUCED_NAMES = tuple(f"{f}_act" for f in REMUS100_FORCE_NAMES)
SATURATION_NAMES = tuple(f"saturated_{a}" for a in REMUS100_ACTUATOR_NAMES)
REMUS100_STEP_AUX = VectorLayout.from_groups(
    *((g, STEP_AUX.group_names(g)) for g in ("decoupling_det", "tau_applied", "tau_cmd", "tracking", "velocity_errors",
                                             "regulated", "attitude", "beyond_limit", "current_speed")),
    ("roll", ("phi",)),
    ("allocation", ALLOCATION_NAMES),
    ("actuator_output", tuple(f"{a}_out" for a in REMUS100_ACTUATOR_NAMES)),  # the actuator states
    ("saturated", SATURATION_NAMES),  # 1 where the allocation asks beyond an actuator's magnitude limit
    ("speed", ("U_r",)),
    ("track_errors", TRACK_ERROR_NAMES),
    ("measurement_error", tuple(f"meas_err_{n}" for n in REMUS100_PLANT_STATES)),  # what the law sees - truth
)
REMUS100_OUTPUT = VectorLayout.from_groups(
    *((g, REMUS100_MEASURED if g == "measured" else OUTPUT.group_names(g)) for g in OUTPUT.groups),
    ("allocation", ALLOCATION_NAMES),
    ("actuator_command", ACTUATOR_COMMAND_NAMES),
    ("produced", PRODUCED_NAMES),
    ("speed", ("U_r",)),
)

REMUS100_LOOP = loop_layout(REMUS100_PLANT_STATES)

#: Every layout of every variant family (``LawOptions.plant``), by the name the manifest gives it.
FAMILY_LAYOUTS = {
    "paper": LAYOUTS,
    "remus100": {"state": REMUS100_STATE, "jet": JET, "exo": REMUS100_EXO, "param": REMUS100_PARAM, "hold": REMUS100_HOLD,
                 "step_aux": REMUS100_STEP_AUX, "control": CONTROL, "output": REMUS100_OUTPUT,
                 "loop": REMUS100_LOOP},
}

#: Controller variants generated into C: name -> builder options
#: (``derivation.controller.LawOptions``; unnamed options take their defaults).
#: Each has a SymPy twin in ``derivation.crosscheck``.
_REMEDY = dict(derivatives="filtered", position_coupling="normalized", velocity_feedforward="none",
               virtual_velocity_limit="smooth")
GENERATED_VARIANTS = {
    "exact_bio": dict(virtual_rates="eq23", cross_terms="corrected", regulator="bio"),
    "exact_linear": dict(virtual_rates="eq23", cross_terms="corrected", regulator="linear"),
    "printed_bio": dict(virtual_rates="eq23", cross_terms="printed", regulator="bio"),
    "xu_bio": dict(virtual_rates="eq47", cross_terms="corrected", regulator="bio"),
    "filtered_bio": dict(regulator="bio", derivatives="filtered"),
    "remedy_bio": dict(regulator="bio", **_REMEDY),
    "remedy_linear": dict(regulator="linear", **_REMEDY),
    "xu_remedy_bio": dict(virtual_rates="eq47", regulator="bio", **_REMEDY),
    # the same laws in the ocean loop: current, measured state, actuators (docs/environment.md)
    "exact_bio_ocean": dict(virtual_rates="eq23", cross_terms="corrected", regulator="bio", environment="ocean"),
    "remedy_bio_ocean": dict(regulator="bio", environment="ocean", **_REMEDY),
    "remedy_linear_ocean": dict(regulator="linear", environment="ocean", **_REMEDY),
    # the paper's laws on the REMUS 100 (docs/remus100_study.md): ideal forces, and its fins and propeller
    "remus100_exact_bio": dict(virtual_rates="eq23", cross_terms="corrected", regulator="bio", plant="remus100"),
    "remus100_remedy_bio": dict(regulator="bio", plant="remus100", **_REMEDY),
    "remus100_fins_exact_bio": dict(virtual_rates="eq23", cross_terms="corrected", regulator="bio", plant="remus100",
                                    inputs="fins"),
    "remus100_fins_remedy_bio": dict(regulator="bio", plant="remus100", inputs="fins", **_REMEDY),
    # the baselines (docs/baselines.md): LOS, integral LOS and adaptive LOS guidance with PID or
    # sliding-mode autopilots, in still water and the ocean, and on the REMUS 100 with its fins
    # (its ideal forces are not generated: the comparison there is of what the fins can do)
    **{f"{prefix}{family}{suffix}": dict(family=family, **options)
       for family in ("los_pid", "ilos_pid", "alos_smc")
       for prefix, suffix, options in (("", "", {}), ("", "_ocean", dict(environment="ocean")),
                                       ("remus100_fins_", "", dict(plant="remus100", inputs="fins")))},
    # PythonVehicleSimulator's REMUS 100 autopilots, on the fins directly (docs/baselines.md §2.5)
    "remus100_fins_pvs_autopilots": dict(family="pvs_autopilots", plant="remus100", inputs="fins"),
}


# --- the navigation filter (docs/navigation.md) ------------------------------------------------------
#: The sensors' biases the filter estimates, each a first-order Gauss-Markov process (docs/environment.md §3,
#: docs/navigation.md §1), by the plant state whose measurement it biases: the gyros' (q, r), the position
#: fix's (x, y), the depth sensor's (z), the AHRS's (theta, psi) and the DVL's (u, v, w).
NAV_BIASED = ("q", "r", "x", "y", "z", "theta", "psi", "u", "v", "w")
#: The filter's state: position (earth, m), pitch and heading (rad), body velocity over the ground (m/s),
#: the horizontal water current (earth, m/s) and the sensors' biases ``b_<state>`` (the unit of the state).
NAV_STATES = ("x", "y", "z", "theta", "psi", "u", "v", "w", "c_n", "c_e") + tuple(f"b_{n}" for n in NAV_BIASED)
#: The process inputs: the gyros' measured pitch and yaw rates (rad/s).
NAV_INPUTS = ("q_m", "r_m")
#: The process noise (white, power spectral densities ``Q_c``): gyro noise (rad/s), the velocity's random
#: walk (acceleration, m/s^2), the current's (m/s^2) and the noise that drives each bias.
NAV_NOISE = ("w_q", "w_r", "w_u", "w_v", "w_w", "w_cn", "w_ce") + tuple(f"w_b{n}" for n in NAV_BIASED)
#: The process model's parameters: the decay rate 1 / tau of each bias (1/s).
NAV_DECAY = tuple(f"k_b_{n}" for n in NAV_BIASED)
#: The model-aided process's inputs besides the gyros: the surge force the vehicle applies (N), and its
#: parameters besides the decay rates: the controller's model of the vehicle (``model_*``, docs/law.md §5).
NAV_FORCE = ("tau_u",)
NAV_MODEL = tuple(f"model_{n}" for n in VEHICLE_PARAMS)
#: The sensor groups the filter in the loop updates with, and the plant states each measures (the
#: groups of auvsim.signals.environment.SENSOR_GROUPS but the gyros, which are its inputs).
NAV_UPDATES = (("position", ("x", "y")), ("depth", ("z",)), ("attitude", ("theta", "psi")),
               ("velocity", ("u", "v", "w")))
NAV_GYROS = ("q", "r")
NAV_MEASURED = tuple(n for _, names in NAV_UPDATES for n in names)


def navigation_layouts(plant_states):
    """The vectors of the filter in the loop of a family whose plant states are ``plant_states``.

    - ``record``: what one filter instant leaves to record: the raw samples (``raw_*``, one per plant state),
      the estimate after the updates (``nav_*``), its variances (``nav_var_*``) and the covariance of x and y
      (``nav_cov_x_y``: with the variances, the horizontal error ellipse), the innovations
      (``innov_*``), the NIS and the gate's decision (1 accepted, 0 rejected) per update group, NaN for a
      group not updated at that instant, and the NEES over the measured states (``NAV_MEASURED``) against
      the true state;
    - ``filter``: the filter's vector that the loop carries between instants: whether it has started, the
      last instant's mean and covariance (column-major), the raw samples the loop writes, the gyros' samples
      of the last instant, the sum of the surge forces the loop applied since then and their count, and
      the last record;
    - ``param``: its settings: the filter step (s), the process model (1: model-aided, 0: kinematic), which
      update groups it fuses (1 or 0), the biases' decay rates (1/s), the controller's model of the vehicle,
      the process noise's PSDs, the measurement variances, the gates (chi-square quantiles) and the initial
      variances.
    """
    raw = tuple(f"raw_{n}" for n in plant_states)
    record = VectorLayout.from_groups(
        ("raw", raw), ("estimate", tuple(f"nav_{n}" for n in NAV_STATES)),
        ("variance", tuple(f"nav_var_{n}" for n in NAV_STATES)), ("horizontal_covariance", ("nav_cov_x_y",)),
        ("innovation", tuple(f"innov_{n}" for n in NAV_MEASURED)),
        ("nis", tuple(f"nis_{g}" for g, _ in NAV_UPDATES)), ("accepted", tuple(f"accepted_{g}" for g, _ in NAV_UPDATES)),
        ("nees", ("nees",)))
    filter_vector = VectorLayout.from_groups(
        ("started", ("nav_started",)), ("mean", tuple(f"mean_{n}" for n in NAV_STATES)),
        ("covariance", tuple(f"P_{r}_{c}" for c in NAV_STATES for r in NAV_STATES)), ("raw", raw),
        ("gyro", tuple(f"gyro_{n}" for n in NAV_GYROS)), ("force", ("force_sum", "force_steps")),
        ("record", tuple(f"last_{n}" for n in record.names)))
    param = VectorLayout.from_groups(
        ("step", ("nav_dt",)), ("process", ("model_aided",)), ("fuse", tuple(f"fuse_{g}" for g, _ in NAV_UPDATES)),
        ("decay", NAV_DECAY), ("model", NAV_MODEL),
        ("process_noise", tuple(f"Qc_{n}" for n in NAV_NOISE)),
        ("measurement_noise", tuple(f"R_{n}" for n in NAV_MEASURED)), ("gate", tuple(f"gate_{g}" for g, _ in NAV_UPDATES)),
        ("initial_variance", tuple(f"P0_{n}" for n in NAV_STATES)))
    return {"filter": filter_vector, "record": record, "param": param}


#: The families that have the filter in their loop, and its vectors (``navigation_layouts``).
NAVIGATION_LAYOUTS = {"paper": navigation_layouts(PLANT_STATES), "remus100": navigation_layouts(REMUS100_PLANT_STATES)}
NAVIGATION_FAMILIES = tuple(sorted(NAVIGATION_LAYOUTS))  # sorted: the manifest's JSON keys are

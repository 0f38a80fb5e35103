"""Names and order of every vector that crosses the generated-code boundary.

This module is the single source of the layouts written to
``generated/manifest.json``: the closed-loop state, the exogenous signal
(reference jet and disturbances) sampled at every Runge-Kutta stage, the
run-time parameters, the hold input (zero-order hold of the control) and the
recorded outputs.  The runtime (``auvsim``) reads the manifest, never this
module, so an installed package and its generated code cannot disagree.
"""

from __future__ import annotations

PROJECT_PREFIX = "auvsim"

#: Plant states: position (NED), attitude (pitch, yaw), body velocities (Eq. 3-4).
PLANT_STATES = ("x", "y", "z", "theta", "psi", "u", "v", "w", "q", "r")
#: Regulator outputs of the shunting model (Eq. 28), one per regulated error.
REGULATOR_STATES = ("S_u", "S_q", "S_r")
#: Disturbance estimates what_i (SPEC section 6).
ESTIMATE_STATES = ("what_u", "what_q", "what_r")
#: Second-order command filters on q_d and r_d (output and its derivative).
#: Integrated in every variant; they feed the law only where
#: ``derivatives="filtered"`` (docs/study.md).
FILTER_STATES = ("xf_q", "xf_q_dot", "xf_r", "xf_r_dot")
STATE_NAMES = PLANT_STATES + REGULATOR_STATES + ESTIMATE_STATES + FILTER_STATES

#: Reference jet p_d, p_d', p_d'', p_d''' (SPEC section 3) and the true
#: disturbance forces/moments on (u, v, w, q, r), sampled at each RK stage.
JET_NAMES = tuple(
    f"{axis}_d{'' if k == 0 else k}" for k in range(4) for axis in ("x", "y", "z")
)
DISTURBANCE_NAMES = ("omega_u", "omega_v", "omega_w", "omega_q", "omega_r")
EXO_NAMES = JET_NAMES + DISTURBANCE_NAMES

#: Vehicle parameters of Eq. (4); d_ii = linear + quadratic * |velocity|.
VEHICLE_PARAMS = (
    "m11", "m22", "m33", "m55", "m66",
    "X_u", "X_uu", "Y_v", "Y_vv", "Z_w", "Z_ww",
    "M_q", "M_qq", "N_r", "N_rr",
    "W_GM",  # rho g Nabla GM_L, N m
)
#: Controller gains and regulator constants (Eq. 17, 23, 28; SPEC 4-6).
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

#: Full parameter vector.  The plant and the controller's internal model have
#: separate vehicle parameters so that model mismatch needs no regeneration.
PARAM_NAMES = (
    tuple(f"plant_{n}" for n in VEHICLE_PARAMS)
    + tuple(f"model_{n}" for n in VEHICLE_PARAMS)
    + CONTROLLER_PARAMS
    + LIMIT_PARAMS
)

#: Zero-order-hold input: flag (> 0.5 means hold) and the held (tau_u, tau_q, tau_r).
HOLD_NAMES = ("hold", "tau_hold_u", "tau_hold_q", "tau_hold_r")

#: Auxiliary output of one RK4 step, evaluated at the step's start (stage 1).
STEP_AUX_NAMES = ("decoupling_det", "tau_u", "tau_q", "tau_r")

#: Outputs of the ``control`` function (used for zero-order-hold sampling).
CONTROL_NAMES = ("tau_u_cmd", "tau_q_cmd", "tau_r_cmd", "tau_u", "tau_q", "tau_r", "decoupling_det")

#: Recorded outputs, evaluated at one time and state.
OUTPUT_NAMES = (
    "tau_u_cmd", "tau_q_cmd", "tau_r_cmd",  # control law before limits
    "tau_u", "tau_q", "tau_r",              # applied to the plant
    "e_x", "e_y", "e_z", "e_theta", "e_psi",
    "e_u", "e_q", "e_r", "e_alpha", "e_beta",
    "u_d", "q_d", "r_d", "alpha_d", "beta_d",
    "u_d_dot", "q_d_dot", "r_d_dot", "alpha_d_dot", "beta_d_dot",
    "q_d_dot_used", "r_d_dot_used",
    "decoupling_det", "G_qu", "G_qq", "G_qr", "G_ru", "G_rq", "G_rr",
    "V5", "E",
    "theta_d", "psi_d", "v_t", "v_p",
)

#: Controller variants generated into C: name -> builder options
#: (``derivation.controller.LawOptions``; unnamed options take their defaults).
_REMEDY = dict(derivatives="filtered", position_coupling="normalized", velocity_feedforward="none",
               virtual_velocity_limit="smooth")
VARIANTS = {
    "paper_bio": dict(virtual_rates="paper", cross_terms="corrected", regulator="bio"),
    "paper_linear": dict(virtual_rates="paper", cross_terms="corrected", regulator="linear"),
    "printed_bio": dict(virtual_rates="paper", cross_terms="printed", regulator="bio"),
    "xu_bio": dict(virtual_rates="xu", cross_terms="corrected", regulator="bio"),
    "filtered_bio": dict(regulator="bio", derivatives="filtered"),
    "remedy_bio": dict(regulator="bio", **_REMEDY),
    "remedy_linear": dict(regulator="linear", **_REMEDY),
    "xu_remedy_bio": dict(virtual_rates="xu", regulator="bio", **_REMEDY),
}

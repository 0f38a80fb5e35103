"""Symbols and the paper's numbers for the SymPy derivation.

Every symbol is a real SymPy ``Symbol`` whose name is fixed by the project
(state, reference jet, disturbances, vehicle parameters, gains, inputs).
Expressions exported by :mod:`derivation.symbolic` use only these symbols
(plus ``t`` where a reference is a function of time).

Notes
-----
The vehicle model is the paper's Eq. (4) with the damping written as
``d11 = X_u + X_uu*|u|`` etc. and ``W_GM = rho g Nabla GM_L``
(docs/model.md §3). The numbers of :func:`paper_values` are those of
docs/model.md §4-5 and docs/law.md §2, §8 (the paper's Section 5 numbers,
with the misprints of the parameter list corrected and the missing values
assumed as stated there).

The vehicle symbols ``m11 .. W_GM`` are the controller's model of the
vehicle; the plant of the simulated closed loop has its own copies
``plant_m11 .. plant_W_GM`` (docs/law.md §5, *Model mismatch*). The
run-time parameters of the builder options (docs/law.md §8-9: command
filter, projection bounds, virtual-velocity limit), the input limits of
Assumption 1 and the zero-order hold of the simulation have symbols too,
so that the closed loop as simulated can be derived here.
"""
from types import SimpleNamespace

import sympy as sp

__all__ = [
    "STATE_NAMES", "JET_NAMES", "DISTURBANCE_NAMES", "VEHICLE_NAMES",
    "PLANT_NAMES", "GAIN_NAMES", "OPTION_NAMES", "LIMIT_NAMES", "HOLD_NAMES",
    "INPUT_NAMES", "BASELINE_STATE_NAMES", "BASELINE_GAIN_NAMES", "symbols", "paper_values", "t",
]

#: Plant state (Eq. 3-4), regulator outputs (Eq. 28), disturbance estimates
#: (docs/law.md §4) and the command filters on q_d, r_d (output and its
#: derivative; docs/law.md §9, docs/default_scenario.md D1).
STATE_NAMES = ("x", "y", "z", "theta", "psi", "u", "v", "w", "q", "r",
               "S_u", "S_q", "S_r", "what_u", "what_q", "what_r",
               "xf_q", "xf_q_dot", "xf_r", "xf_r_dot",
               "tau_act_u", "tau_act_q", "tau_act_r")
#: The plant state as the controller sees it in the ocean loop (docs/environment.md §3).
SEEN_NAMES = tuple(f"seen_{n}" for n in STATE_NAMES[:10])
#: Reference jet: ``x_dk`` is the k-th time derivative of ``x_d``.
JET_NAMES = tuple(f"{c}_d{k if k else ''}" for k in range(4) for c in "xyz")
DISTURBANCE_NAMES = ("omega_u", "omega_v", "omega_w", "omega_q", "omega_r")
VEHICLE_NAMES = ("m11", "m22", "m33", "m55", "m66", "X_u", "X_uu", "Y_v",
                 "Y_vv", "Z_w", "Z_ww", "M_q", "M_qq", "N_r", "N_rr", "W_GM",
                 "m")
#: Earth-frame current (north, east, down), its rate, and the sensor errors.
CURRENT_NAMES = ("current_n", "current_e", "current_d")
CURRENT_RATE_NAMES = ("current_n_dot", "current_e_dot", "current_d_dot")
#: The water's own acceleration (earth frame): what the Froude-Krylov force multiplies.
CURRENT_ACCELERATION_NAMES = ("current_n_acc", "current_e_acc", "current_d_acc")
NOISE_NAMES = tuple(f"noise_{n}" for n in STATE_NAMES[:10])
#: First-order actuators: on flag, time constants, rate limits (docs/environment.md §4).
ACTUATOR_NAMES = ("actuator_on", "actuator_T_u", "actuator_T_q", "actuator_T_r",
                  "actuator_rate_u", "actuator_rate_q", "actuator_rate_r")
#: The plant's own vehicle parameters (the closed loop as simulated).
PLANT_NAMES = tuple(f"plant_{n}" for n in VEHICLE_NAMES)
GAIN_NAMES = ("k1", "k2", "k3", "k4", "k5", "c_u", "c_q", "c_r",
              "A_u", "A_q", "A_r", "B_u", "B_q", "B_r", "D_u", "D_q", "D_r",
              "sigma_u", "sigma_q", "sigma_r")
#: Run-time parameters of the builder options (docs/law.md §8-9): command
#: filter bandwidth and damping, projection bounds of the estimates (inf =
#: off) and the bound of the smooth virtual-velocity limit (inf = off).
OPTION_NAMES = ("filter_omega", "filter_zeta", "what_max_u", "what_max_q",
                "what_max_r", "virtual_velocity_max")
#: Input limits of Assumption 1 (docs/default_scenario.md D7; inf = none).
LIMIT_NAMES = ("tau_max_u", "tau_max_q", "tau_max_r")
#: Zero-order hold of the simulation: flag (> 0.5 = hold) and held inputs.
HOLD_NAMES = ("hold", "tau_hold_u", "tau_hold_q", "tau_hold_r",
              "measuring") + tuple(f"meas_{n}" for n in STATE_NAMES[:10])
INPUT_NAMES = ("tau_u", "tau_q", "tau_r")
#: The baseline controllers' states and gains (docs/baselines.md): integrators, ILOS states, ALOS
#: crab-angle estimates, reference models; lookahead distances, guidance, speed-law and autopilot gains.
BASELINE_STATE_NAMES = ("int_u", "int_theta", "int_psi", "ilos_y", "ilos_z", "crab_h", "crab_v",
                        "psi_ref", "psi_ref_rate", "psi_ref_acc", "theta_ref", "theta_ref_rate", "theta_ref_acc",
                        # PythonVehicleSimulator's depth autopilot (pvs_autopilots, docs/baselines.md §2.5): the
                        # low-passed depth command z_f and the integral of z - z_f
                        "depth_cmd_filtered", "int_depth")
BASELINE_GAIN_NAMES = (
    "los_delta_h", "los_delta_v", "ilos_kappa_h", "ilos_kappa_v", "alos_gamma_h", "alos_gamma_v",
    "speed_k", "speed_delta",
    "pid_kp_u", "pid_ki_u", "pid_kp_theta", "pid_kd_theta", "pid_ki_theta", "pid_kp_psi", "pid_kd_psi", "pid_ki_psi",
    "smc_lambda_theta", "smc_lambda_psi", "smc_kd_theta", "smc_kd_psi", "smc_k_theta", "smc_k_psi",
    "smc_phi_theta", "smc_phi_psi",
    "ref_omega_theta", "ref_omega_psi", "ref_zeta_theta", "ref_zeta_psi",
    # PythonVehicleSimulator's REMUS 100 autopilots on the fins (pvs_autopilots, docs/baselines.md §2.5): depth
    # low-pass and PI (omega_z, Kp_z, T_z), pitch PID on the stern planes (Kp, Kd, Ki, K_w), the Nomoto model
    # (T, K), the heading's integral sliding mode (lambda, K_d, K_sigma, phi), its rate-limited reference model
    # (omega, zeta, r_max in rad/s) and the constant shaft speed (rpm; 0: the speed law)
    "pvs_omega_z", "pvs_kp_z", "pvs_t_z", "pvs_kp_theta", "pvs_kd_theta", "pvs_ki_theta", "pvs_k_w",
    "pvs_nomoto_t", "pvs_nomoto_k", "pvs_lambda", "pvs_kd", "pvs_k_sigma", "pvs_phi",
    "pvs_ref_omega", "pvs_ref_zeta", "pvs_r_max", "pvs_rpm",
)

#: Time (only for references given as functions of time).
t = sp.Symbol("t", real=True)

_ALL = STATE_NAMES + JET_NAMES + DISTURBANCE_NAMES + VEHICLE_NAMES \
    + GAIN_NAMES + INPUT_NAMES + PLANT_NAMES + OPTION_NAMES + LIMIT_NAMES \
    + HOLD_NAMES + CURRENT_NAMES + CURRENT_RATE_NAMES + CURRENT_ACCELERATION_NAMES + NOISE_NAMES \
    + ACTUATOR_NAMES + SEEN_NAMES + BASELINE_STATE_NAMES + BASELINE_GAIN_NAMES
_SYMS = {name: sp.Symbol(name, real=True) for name in _ALL}
_SYMS["t"] = t


def symbols():
    """Return a namespace holding every project symbol.

    Returns
    -------
    types.SimpleNamespace
        Attribute per symbol name (``ns.x``, ``ns.x_d2``, ``ns.tau_q``, ...),
        plus the tuples ``ns.plant_state`` (x .. r), ``ns.state`` (all 20
        states), ``ns.nu`` (u, v, w, q, r), ``ns.jet`` (list of 4 tuples
        ``(x_dk, y_dk, z_dk)``), ``ns.tau``, ``ns.omega``, ``ns.what``,
        ``ns.S``, ``ns.filter`` (xf_q, xf_q_dot, xf_r, xf_r_dot),
        ``ns.vehicle``, ``ns.plant_vehicle``, ``ns.gains``, ``ns.tau_max``
        and ``ns.tau_hold``, and ``ns.all`` (a dict name -> symbol). The
        same objects are returned on every call.
    """
    s = SimpleNamespace(**_SYMS)
    s.all = dict(_SYMS)
    s.state = tuple(_SYMS[n] for n in STATE_NAMES)
    s.plant_state = s.state[:10]
    s.nu = s.state[5:10]
    s.S = s.state[10:13]
    s.what = s.state[13:16]
    s.filter = s.state[16:20]
    s.actuator = s.state[20:23]
    s.seen = tuple(_SYMS[n] for n in SEEN_NAMES)
    s.current = tuple(_SYMS[n] for n in CURRENT_NAMES)
    s.current_rate = tuple(_SYMS[n] for n in CURRENT_RATE_NAMES)
    s.current_acceleration = tuple(_SYMS[n] for n in CURRENT_ACCELERATION_NAMES)
    s.measured = tuple(_SYMS[n] for n in HOLD_NAMES[5:])
    s.jet = [tuple(_SYMS[f"{c}_d{k if k else ''}"] for c in "xyz")
             for k in range(4)]
    s.tau = tuple(_SYMS[n] for n in INPUT_NAMES)
    s.omega = tuple(_SYMS[n] for n in DISTURBANCE_NAMES)
    s.vehicle = tuple(_SYMS[n] for n in VEHICLE_NAMES)
    s.plant_vehicle = tuple(_SYMS[n] for n in PLANT_NAMES)
    s.gains = tuple(_SYMS[n] for n in GAIN_NAMES)
    s.tau_max = tuple(_SYMS[n] for n in LIMIT_NAMES)
    s.tau_hold = tuple(_SYMS[n] for n in HOLD_NAMES[1:4])
    s.baseline = tuple(_SYMS[n] for n in BASELINE_STATE_NAMES)
    return s


def paper_values():
    """The paper's Section 5 numbers as a dict symbol-name -> float.

    Returns
    -------
    dict
        Vehicle parameters (docs/model.md §4: m11 = 215, m22 = m33 = 265,
        m55 = m66 = 80, d11 = 70 + 100|u|, d22 = d33 = 100 + 200|.|,
        d55 = d66 = 50 + 100|.|, W_GM = 36.3 N m), gains (docs/law.md §8:
        k = (2, 0.5, 1, 0.5, 0.5), c = (0.5, 0.1, 0.1)), bio-inspired
        parameters (docs/law.md §2, B = D), sigma = 0 and the constant
        disturbances of docs/model.md §5. Only the paper's symbols: the
        plant copies and the option parameters are not set.
    """
    v = dict(m11=215.0, m22=265.0, m33=265.0, m55=80.0, m66=80.0,
             X_u=70.0, X_uu=100.0, Y_v=100.0, Y_vv=200.0, Z_w=100.0,
             Z_ww=200.0, M_q=50.0, M_qq=100.0, N_r=50.0, N_rr=100.0,
             W_GM=36.3, m=185.0,
             k1=2.0, k2=0.5, k3=1.0, k4=0.5, k5=0.5,
             c_u=0.5, c_q=0.1, c_r=0.1,
             A_u=12.0, A_q=14.5, A_r=14.0, B_u=10.0, B_q=9.0, B_r=9.5,
             D_u=10.0, D_q=9.0, D_r=9.5,
             sigma_u=0.0, sigma_q=0.0, sigma_r=0.0,
             omega_u=0.5, omega_v=0.0, omega_w=0.0, omega_q=0.1, omega_r=0.1)
    return v

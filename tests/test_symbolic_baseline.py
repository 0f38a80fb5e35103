"""The SymPy twin of the baselines (``derivation/symbolic/baseline.py``) against docs/baselines.md §1-§4.

Independently of CasADi (``tests/test_crosscheck.py`` then holds CasADi against the twin).
"""
import numpy as np
import pytest
import sympy as sp

from derivation.symbolic import baseline as B
from derivation.symbolic import symbols
from derivation.symbolic.closed_loop import path_frame_errors
from derivation.symbolic.model import controller_model_rhs, total_derivative
from derivation.symbolic.numeric import evaluate, max_rel_error, random_points
from derivation.symbolic.reference import reference_quantities

TOL = 1e-10


def _points(n=100, seed=11, **fixed):
    return random_points(n, seed=seed, pitch_max=np.radians(80), **fixed)


def ssa_diff(a, b):
    """``a - b`` wrapped to (-pi, pi]."""
    return B.ssa(a - b)


def test_the_track_errors_are_the_path_frame_errors():
    """R(theta_p, psi_p)^T (p - p_d) (§1.1) and the tangent / normal / binormal form of the recorded ones."""
    p = _points()
    assert max_rel_error(evaluate(B.track_errors(), p), evaluate(path_frame_errors(), p)) < TOL


#: The families guided by the path angles in both planes (pvs_autopilots holds the reference's depth, §2.5).
PATH_GUIDED = tuple(f for f in B.BASELINE_FAMILIES if f != B.PVS)


@pytest.mark.parametrize("family", PATH_GUIDED)
def test_on_the_path_the_commands_are_the_path_and_the_reference(family):
    """On p_d with the guidance states at zero: theta_cmd = theta_p, psi_cmd = psi_p, u_cmd = u_ff (§1)."""
    s = symbols()
    p = _points(ilos_y=0.0, ilos_z=0.0, crab_h=0.0, crab_v=0.0)
    p.update(x=p["x_d"], y=p["y_d"], z=p["z_d"])
    ref = reference_quantities()
    theta_cmd, psi_cmd, rates = B.guidance(family)
    assert max_rel_error(evaluate(theta_cmd - ref["theta_d"], p), 0) < TOL
    assert max_rel_error(evaluate(ssa_diff(psi_cmd, ref["psi_d"]), p), 0) < TOL
    u_ff = s.x_d1 * sp.cos(s.theta) * sp.cos(s.psi) + s.y_d1 * sp.cos(s.theta) * sp.sin(s.psi) - s.z_d1 * sp.sin(s.theta)
    assert max_rel_error(evaluate(B.speed_command() - u_ff, p), 0) < TOL
    for rate in rates.values():  # the guidance states rest on the path
        assert max_rel_error(evaluate(rate, p), 0) < TOL


@pytest.mark.parametrize("family", B.BASELINE_FAMILIES)
def test_the_law_is_explicit_and_lacks_the_papers_virtual_velocities(family):
    """No rate depends on tau (§2): G = 0, det(I - G) = 1; the outputs of §4 a baseline lacks are NaN."""
    s = symbols()
    q = B.recorded_quantities(B.BaselineDesign(family=family))
    assert not q["tau"].free_symbols & set(s.tau)
    assert all(not sp.sympify(r).free_symbols & set(s.tau) for r in B.command_rates(family))
    assert q["G"] == sp.zeros(3, 3) and q["det"] == 1
    assert all(q[name] is sp.nan for name in B.NAN_OUTPUTS)


@pytest.mark.parametrize("family", PATH_GUIDED)  # pvs_autopilots: test_pvs_surge_integrator_is_every_baselines
def test_the_integrals_enter_their_inputs_with_a_minus_sign(family):
    """The premise of the anti-windup (§2.4): d tau_i / d int_i < 0, so tau_i e_i < 0 means that integrating
    pushes tau_i further from zero."""
    s = symbols()
    law = B.autopilots(family)
    p = _points()
    for tau, integral in zip(law["tau"], (s.int_u, s.int_theta, s.int_psi)):
        assert np.all(evaluate(sp.diff(tau, integral), p) < 0), (family, integral)


@pytest.mark.parametrize("family", ("ilos_pid", "alos_smc"))
def test_the_command_rates_by_the_chain_rule_equal_the_partial_derivatives(family):
    s = symbols()
    theta_cmd, psi_cmd, rates = B.guidance(family)
    model = {k: v.subs({w: 0 for w in s.what}) for k, v in controller_model_rhs().items()}
    partial = total_derivative(sp.Matrix([B.speed_command(), theta_cmd, psi_cmd]), {**model, **rates},
                               method="partial")
    p = _points()
    assert max_rel_error(evaluate(sp.Matrix(B.command_rates(family)), p), evaluate(partial, p)) < TOL


def test_the_anti_windup_stops_only_beyond_the_limit_and_outward():
    s = symbols()
    rate = B.anti_windup(s.int_u, s.tau_u, s.tau_max_u)  # any expression as the error
    values = {(tau, e): float(rate.subs({s.int_u: e, s.tau_u: tau, s.tau_max_u: 10}))
              for tau in (-20, -5, 5, 20) for e in (-1, 1)}
    assert values == {(-20, -1): -1, (-20, 1): 0, (-5, -1): -1, (-5, 1): 1,
                      (5, -1): -1, (5, 1): 1, (20, -1): 0, (20, 1): 1}
    assert float(rate.subs({s.int_u: 1, s.tau_u: -1e9, s.tau_max_u: sp.oo})) == 1  # no limit: never stops


# --- pvs_autopilots: PythonVehicleSimulator's REMUS 100 autopilots on the fins (docs/baselines.md §2.5) ----------
#
# The NumPy formulas below are written from §2.5 here, independently of derivation/symbolic/baseline.py.

PVS_DESIGN = B.BaselineDesign(family=B.PVS)
#: On the REMUS 100 its law is that of the loop with sensors (it reads them where they are on).
PVS_SEEING = B.BaselineDesign(family=B.PVS, environment="ocean")


def _wrap(a):
    return np.arctan2(np.sin(a), np.cos(a))


def _pvs_fins_by_hand(p):
    """(theta_d, delta_s, sigma, delta_r) of §2.5 in NumPy."""
    theta_d = p["pvs_kp_z"] * ((p["z"] - p["depth_cmd_filtered"]) + p["int_depth"] / p["pvs_t_z"])
    delta_s = (p["pvs_kp_theta"] * _wrap(p["theta"] - theta_d) + p["pvs_kd_theta"] * p["q"]
               + p["pvs_ki_theta"] * p["int_theta"] + p["pvs_k_w"] * p["w"])
    lam = p["pvs_lambda"]
    e_psi = _wrap(p["psi"] - p["psi_ref"])
    e_r = p["r"] - p["psi_ref_rate"]
    sigma = e_r + 2 * lam * e_psi + lam**2 * p["int_psi"]
    r_r = p["psi_ref_rate"] - 2 * lam * e_psi - lam**2 * p["int_psi"]
    r_r_dot = p["psi_ref_acc"] - 2 * lam * e_r - lam**2 * e_psi
    delta_r = (p["pvs_nomoto_t"] * r_r_dot + r_r - p["pvs_kd"] * sigma
               - p["pvs_k_sigma"] * np.clip(sigma / p["pvs_phi"], -1, 1)) / p["pvs_nomoto_k"]
    return theta_d, delta_s, sigma, delta_r


def test_pvs_fin_commands_at_hand_computed_points():
    """delta_s and delta_r of §2.5 at PVS's gains, the numbers worked by hand: theta_d = 0.1 (2 + 50 / 100)
    = 0.25, delta_s = 5 (0.1 - 0.25) + 2 (0.02) + 0.3 (0.4) + 5 (-0.01) = -0.64 (pitch up: bow-up moment);
    e_psi = 0.1, int_psi = 1, sigma = e_r + 0.02 + 0.01, in the boundary layer (r = 0.05: sigma = 0.05,
    delta_r = (-0.001 - 0.025 - 0.025) / 0.25 = -0.204) and beyond it (r = 0.2: sigma = 0.2, sat = 1,
    delta_r = (-0.031 - 0.1 - 0.05) / 0.25 = -0.724), and with the sign of sigma reversed (sat = -1)."""
    law = B.pvs_autopilots()
    pvs = dict(pvs_omega_z=0.02, pvs_kp_z=0.1, pvs_t_z=100.0, pvs_kp_theta=5.0, pvs_kd_theta=2.0, pvs_ki_theta=0.3,
               pvs_k_w=5.0, pvs_nomoto_t=1.0, pvs_nomoto_k=0.25, pvs_lambda=0.1, pvs_kd=0.5, pvs_k_sigma=0.05,
               pvs_phi=0.1, pvs_ref_omega=0.1, pvs_ref_zeta=1.0, pvs_r_max=np.radians(5))
    p = _points(n=3, theta=0.1, z=12.0, depth_cmd_filtered=10.0, int_depth=50.0, q=0.02, int_theta=0.4, w=-0.01,
                psi=0.3, psi_ref=0.2, psi_ref_rate=0.03, psi_ref_acc=0.004, int_psi=1.0, r=[0.05, 0.2, -0.3], **pvs)
    delta_s, delta_r = evaluate(law["delta_s"], p), evaluate(law["delta_r"], p)
    assert np.allclose(delta_s, -0.64, rtol=0, atol=1e-12)
    # r = -0.3: e_r = -0.33, sigma = -0.3, sat = -1; r_r' = 0.004 + 0.066 - 0.001 = 0.069
    assert np.allclose(delta_r, [-0.204, -0.724, (0.069 - 0.5 * -0.3 + 0.05) / 0.25], rtol=0, atol=1e-12)
    assert np.allclose(evaluate(law["theta_cmd"], p), 0.25, rtol=0, atol=1e-14)


def test_pvs_fin_commands_equal_the_formulas_at_random_points():
    """At random points (every state and gain drawn; the boundary layer both saturated and linear; headings
    that wrap) the twin's fin commands, pitch command and sliding surface are §2.5's, computed in NumPy."""
    law = B.pvs_autopilots()
    p = _points(n=400, seed=5)
    theta_d, delta_s, sigma, delta_r = _pvs_fins_by_hand(p)
    ratio = np.abs(sigma / p["pvs_phi"])
    assert np.sum(ratio > 1) > 20 and np.sum(ratio < 1) > 20  # both branches of sat
    assert np.sum(np.abs(p["psi"] - p["psi_ref"]) > np.pi) > 20  # the wrap
    for key, expected in (("theta_cmd", theta_d), ("delta_s", delta_s), ("sigma", sigma), ("delta_r", delta_r)):
        assert max_rel_error(evaluate(law[key], p), expected) < TOL, key


def test_pvs_states_and_rate_limit():
    """The rates of the family's states (§2.5): the depth low-pass and integral, the pitch and heading integrals
    without anti-windup, the reference model of §2.3 with psi_ref_rate' = 0 exactly where |psi_ref_rate| >= r_max
    and psi_ref_acc psi_ref_rate > 0; the states it does not use at rest."""
    s = symbols()
    rhs = B.controller_rhs(PVS_DESIGN)
    r_max = np.radians(5)
    rate = np.array([0.1, 0.1, 0.05, -0.1, -0.1, r_max, -r_max, 0.0])
    acc = np.array([0.2, -0.2, 0.2, -0.2, 0.2, 1e-3, -1e-3, 0.3])
    stopped = np.array([1, 0, 0, 1, 0, 1, 1, 0], dtype=bool)
    p = _points(n=rate.size, psi_ref_rate=rate, psi_ref_acc=acc, pvs_r_max=r_max)
    assert np.array_equal(evaluate(rhs[s.psi_ref_rate], p), np.where(stopped, 0.0, acc))
    p = _points(n=300, seed=7)
    theta_d, *_ = _pvs_fins_by_hand(p)
    omega, zeta = p["pvs_ref_omega"], p["pvs_ref_zeta"]
    e_cross = evaluate(B.track_errors()[1], p)
    psi_cmd = np.arctan2(p["y_d1"], p["x_d1"]) - np.arctan(e_cross / p["los_delta_h"])
    limited = (np.abs(p["psi_ref_rate"]) >= p["pvs_r_max"]) & (p["psi_ref_acc"] * p["psi_ref_rate"] > 0)
    assert 0 < np.sum(limited) < p["psi"].size
    expected = {
        s.depth_cmd_filtered: p["pvs_omega_z"] * (p["z_d"] - p["depth_cmd_filtered"]),
        s.int_depth: p["z"] - p["depth_cmd_filtered"],
        s.int_theta: _wrap(p["theta"] - theta_d),
        s.int_psi: _wrap(p["psi"] - p["psi_ref"]),
        s.psi_ref: p["psi_ref_rate"],
        s.psi_ref_rate: np.where(limited, 0.0, p["psi_ref_acc"]),
        s.psi_ref_acc: omega**3 * _wrap(psi_cmd - p["psi_ref"]) - (2 * zeta + 1) * omega * p["psi_ref_acc"]
        - (2 * zeta + 1) * omega**2 * p["psi_ref_rate"],
    }
    for state, value in expected.items():
        assert max_rel_error(evaluate(rhs[state], p), value) < TOL, state
    for state in (s.ilos_y, s.ilos_z, s.crab_h, s.crab_v, s.theta_ref, s.theta_ref_rate, s.theta_ref_acc):
        assert rhs[state] == 0, state


def test_pvs_surge_integrator_is_every_baselines():
    """int_u keeps §2.4's conditional integration against the PI surge's own command (the one integrator
    that is not PVS's); its premise, d tau_u / d int_u < 0, holds."""
    s = symbols()
    law = B.pvs_autopilots()
    p = _points()
    assert np.all(evaluate(sp.diff(law["tau_u"], s.int_u), p) < 0)
    rate = law["integrator_rhs"][s.int_u]
    assert rate == B.anti_windup(law["e_u"], law["tau_u"], s.tau_max_u)
    tau_u, e_u = evaluate(law["tau_u"], p), evaluate(law["e_u"], p)
    stop = (np.abs(tau_u) > p["tau_max_u"]) & (tau_u * e_u < 0)
    assert 0 < stop.sum() < stop.size
    value = evaluate(rate, p)
    assert np.all(value[stop] == 0) and max_rel_error(value, np.where(stop, 0.0, e_u)) < TOL


def test_pvs_recorded_outputs():
    """§2.5, §4: e_q = q (no pitch-rate target, q_d = 0), e_r = r - psi_ref_rate, r_d = psi_ref_rate, the
    fed-forward accelerations 0 and psi_ref_acc, regulated = (Kp_u e_u + Ki_u int_u, delta_s, delta_r),
    theta_cmd = the depth loop's theta_d, psi_cmd = the LOS heading command; the law is explicit."""
    s = symbols()
    q = B.recorded_quantities(PVS_DESIGN)
    law = B.pvs_autopilots()
    assert q["e_q"] == s.q and q["q_d"] == 0 and q["q_d_dot"] == 0 and q["q_d_dot_used"] == 0
    assert q["e_r"] == s.r - s.psi_ref_rate and q["r_d"] == s.psi_ref_rate and q["r_d_dot"] == s.psi_ref_acc
    assert q["regulated_u"] == s.pid_kp_u * q["e_u"] + s.pid_ki_u * s.int_u
    assert (q["regulated_q"], q["regulated_r"]) == (law["delta_s"], law["delta_r"])
    assert q["attitude_commands"][0] == law["theta_cmd"]
    assert q["attitude_commands"][1] == B.guidance("los_pid")[1]
    assert list(q["commands"]) == [law["tau_u"], law["delta_s"], law["delta_r"]]
    assert q["G"] == sp.zeros(3, 3) and q["det"] == 1 and all(q[k] is sp.nan for k in B.NAN_OUTPUTS)


def test_pvs_exists_only_on_the_remus_fins():
    from derivation.symbolic.remus100_closed_loop import Remus100Design
    with pytest.raises(ValueError, match="environment"):
        Remus100Design(law=B.BaselineDesign(family=B.PVS), inputs="fins")
    with pytest.raises(ValueError, match="fins"):
        Remus100Design(law=PVS_SEEING, inputs="forces")
    Remus100Design(law=PVS_SEEING, inputs="fins")


def _remus_point(n, seed, **fixed):
    """Random controller points on the documented REMUS 100, in still water (the relative velocity is nu)."""
    from derivation import remus100_parameters
    p = _points(n=n, seed=seed)
    p.update({f"plant_{k}": np.full(n, v) for k, v in remus100_parameters.values().items()})
    rng = np.random.default_rng(seed)
    p["u"] = rng.uniform(0.3, 2.5, n)  # forward, above and below the allocation's speed floor
    for name in ("current_n", "current_e", "current_d", "phi", "p"):
        p[name] = np.zeros(n)
    p.update(n_max=np.full(n, 1525.0), delta_s_max=np.full(n, 0.35), delta_r_max=np.full(n, 0.35))
    p.update({k: np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy() for k, v in fixed.items()})
    # no sensors: the law sees the true state
    p["measuring"] = np.zeros(n)
    s = symbols()
    p.update({seen.name: p[x.name] for seen, x in zip(s.seen, s.plant_state)})
    return p


def _remus_forces(n_rpm, delta_s, delta_r, p):
    """docs/remus100.md §5.1's maps through the SymPy REMUS twin's actuator_forces (nu_r = nu: no current)."""
    from derivation.symbolic import remus100 as SR
    args = [SR.S.all[k] for k in SR.ARG_NAMES]
    fn = sp.lambdify(args, list(SR.actuator_forces()), modules="numpy")
    values = dict(n=n_rpm, delta_s=delta_s, delta_r=delta_r)
    values.update({k: p[k] for k in ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi")})
    values.update({k: p[f"plant_{k}"] for k in SR.REMUS100_PARAMS})
    size = np.size(n_rpm)
    return np.array([np.broadcast_to(np.asarray(v, dtype=float), (size,))
                     for v in fn(*(np.broadcast_to(np.asarray(values.get(k, 0.0), dtype=float), (size,))
                                   for k in SR.ARG_NAMES))])


def test_pvs_allocation_constant_rpm_and_speed_law():
    """The loop's allocation (§2.5): the fin angles as commanded; the shaft at pvs_rpm where pvs_rpm > 0 (the
    speed law not read), else the propeller speed whose surge force, with the fins' drag at the commanded
    angles, is the PI surge's tau_u (forward and reversing shaft); the commands limited to the magnitudes;
    tau (and the demand, with the hold flag on or off) the (X, M, N) of the limited commands."""
    from derivation.symbolic.remus100_closed_loop import Remus100Design
    from derivation.symbolic.remus100_closed_loop import evaluate as remus_evaluate
    design = Remus100Design(law=PVS_SEEING, inputs="fins")
    law = B.pvs_autopilots()
    n = 60
    rpm = np.where(np.arange(n) % 2 == 0, 0.0, np.linspace(500, 1600, n))
    p = _remus_point(n, seed=9, pvs_rpm=rpm, hold=np.arange(n) % 3 == 0)
    out = remus_evaluate(design, ("allocation", "actuator_command", "tau", "tau_demand"), p)
    tau_u, delta_s, delta_r = (evaluate(law[k], p) for k in ("tau_u", "delta_s", "delta_r"))
    n_alloc = out["allocation"][0]
    assert np.array_equal(out["allocation"][1:], np.array([delta_s, delta_r]))
    constant = rpm > 0
    assert np.array_equal(n_alloc[constant], rpm[constant])
    speed_law = ~constant
    X = _remus_forces(n_alloc, delta_s, delta_r, p)[0]
    assert max_rel_error(X[speed_law], tau_u[speed_law]) < 1e-9
    assert np.any(n_alloc[speed_law] < 0) and np.any(n_alloc[speed_law] > 0)  # both branches of the inverse
    limits = np.array([p["n_max"], p["delta_s_max"], p["delta_r_max"]])
    limited = np.clip(out["allocation"], -limits, limits)
    assert np.array_equal(out["actuator_command"], limited)
    assert np.any(np.abs(out["allocation"]) > limits) and np.any(np.abs(out["allocation"]) < limits)
    forces = _remus_forces(*limited, p)
    assert max_rel_error(out["tau"], forces[[0, 4, 5]]) < 1e-12
    assert np.array_equal(out["tau_demand"], out["tau"])  # no hold of this family's demand


def test_pvs_propeller_inverse_is_the_allocations():
    """The closed-form propeller inverse of the pvs allocation equals the REMUS twin's sympy.solve one
    (docs/remus100.md §5.2 step 3), on both branches."""
    from derivation.symbolic import remus100 as SR
    from derivation.symbolic.remus100_closed_loop import propeller_speed
    thrust = sp.Symbol("T_test", real=True)
    mine = propeller_speed(thrust, SR.S.nu)
    # the allocation's n at zero fin demands: its fins are at zero, so its thrust is tau_u / (1 - t)
    theirs = SR.allocation()[0].xreplace({SR.S.tau_q: 0, SR.S.tau_r: 0, SR.S.tau_u: thrust * (1 - SR.P["t_prop"])})
    from derivation import remus100_parameters
    values = {SR.P[k]: v for k, v in remus100_parameters.values().items()}
    for u, T in ((1.5, 8.0), (1.5, -2.0), (1.5, -3.0), (1.5, -50.0), (0.2, 30.0), (2.0, -4.5)):
        at = {**values, SR.S.u: u, SR.S.v: 0.05, SR.S.w: -0.02, thrust: T}
        assert abs(float(mine.xreplace(at)) - float(theirs.xreplace(at))) < 1e-9 * max(1.0, abs(float(mine.xreplace(at))))
